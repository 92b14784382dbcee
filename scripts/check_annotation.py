#!/usr/bin/env python3
"""Annotated exports read back: for every capture converted with the analysis options, the annotation
document recovered from the .glb (pygltflib: animations[0].extras.mocapseg) and from the .usda (usd-core:
customLayerData mocapseg.annotation) must equal, after a JSON round trip, the one `mocapseg segment --json`
prints for the same file and options; and the annotated .glb's binary buffer must be byte-identical to
the un-annotated conversion's (the same animation, no copied keys).

usage: check_annotation.py BIN ANNOTATED_DIR PLAIN_GLB_DIR -- SEGMENT_OPTIONS...
ANNOTATED_DIR holds glb/, gltf/ and usda/ from `mocapseg batch ... --to glb|usda` with their --json reports."""
import json
import subprocess
import sys
from pathlib import Path

import pygltflib
from pxr import Sdf


def main():
    sep = sys.argv.index("--")
    binary, annotated, plain = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3])
    options = sys.argv[sep + 1:]
    reports = json.loads((annotated / "glb.json").read_text())
    usd_reports = {r["input"]: r["output"] for r in json.loads((annotated / "usda.json").read_text()) if r["ok"]}
    gltf_reports = {r["input"]: r["output"] for r in json.loads((annotated / "gltf.json").read_text()) if r["ok"]}
    plain_reports = {r["input"]: r["output"] for r in json.loads((plain.parent / "glb.json").read_text()) if r["ok"]}
    checked = failed = without = 0
    for r in reports:
        if not r["ok"]:
            print(f"{r['input']}: FAILED to convert: {r['message']}")
            failed += 1
            continue
        inp = r["input"]
        gl = pygltflib.GLTF2().load(r["output"])
        extras = (gl.animations[0].extras or {}) if gl.animations else {}
        doc_glb = extras.get("mocapseg") if isinstance(extras, dict) else None
        if doc_glb is None or "bodies" not in doc_glb:
            scene = (gl.scenes[0].extras or {}) if gl.scenes else {}
            doc_glb = scene.get("mocapseg", {}).get("annotation")
        gj = pygltflib.GLTF2().load(gltf_reports[inp])
        gj_extras = (gj.animations[0].extras or {}) if gj.animations else {}
        doc_gltf = gj_extras.get("mocapseg") if isinstance(gj_extras, dict) else None
        if doc_gltf is None or "bodies" not in doc_gltf:
            doc_gltf = ((gj.scenes[0].extras or {}) if gj.scenes else {}).get("mocapseg", {}).get("annotation")
        layer = Sdf.Layer.FindOrOpen(usd_reports[inp])
        data = dict(layer.customLayerData).get("mocapseg", {})
        doc_usd = json.loads(data["annotation"]) if "annotation" in data else None
        seg = subprocess.run([binary, "segment", inp, "--json", *options], capture_output=True, text=True)
        problems = []
        if seg.returncode != 0:
            if doc_glb is None and doc_gltf is None and doc_usd is None and "no rigid body" in seg.stderr:
                without += 1
                print(f"{inp}: nothing to segment; written without annotation, as the CLI said")
                continue
            problems.append(f"segment failed: {seg.stderr.strip()}")
        else:
            doc = json.loads(seg.stdout)
            nothing = not doc["bodies"] and any(w["kind"] == "nothing-to-segment" for w in doc.get("warnings", []))
            if nothing and doc_glb is None and doc_gltf is None and doc_usd is None:
                without += 1
                print(f"{inp}: nothing to segment (an empty annotation, exit 0); written without annotation")
                continue
            if doc_glb != doc:
                problems.append("GLB annotation differs from segment --json")
            if doc_gltf != doc:
                problems.append(".gltf annotation differs from segment --json")
            if doc_usd != doc:
                problems.append("USD annotation differs from segment --json")
        if Path(plain_reports[inp]).exists():
            a = pygltflib.GLTF2().load(r["output"]).binary_blob()
            b = pygltflib.GLTF2().load(plain_reports[inp]).binary_blob()
            if a != b:
                problems.append("binary buffer differs from the un-annotated conversion")
        if problems:
            failed += 1
            print(f"{inp}: FAILED: {'; '.join(problems)}")
        else:
            checked += 1
    print(f"check_annotation: {checked} annotated files read back equal to segment --json from .glb, .gltf and .usda "
          f"with buffers identical to the plain conversion, {without} with nothing to segment, {failed} failed")
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
