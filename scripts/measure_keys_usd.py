#!/usr/bin/env python3
"""Sparse keys in USD, measured: for each take, the key-per-frame `.usda` and the `--key-error D` one at
each bound, read by usd-core (scripts/check_usd_keys.py: the worst world-position error over every joint
and marker at every frame, by UsdSkel and by its own interpolation; validators), with the time samples and
the bytes of both.

    measure_keys_usd.py [--bounds 0.001,0.005] [--only SUBSTRING,...] [--out DIR] [--bin target/release/mocapseg]

Takes: every capture under ../shared/data (BVH, C3D, TRC, ASF/AMC, FBX, glTF) that `--only` names (all
when it is empty). Values are time samples times the array's length (joints or markers), the figure a
per-channel count compares with. Prints a Markdown table per bound; a take mocapseg cannot convert is
left out with its reason. A check that fails (over the bound, a validator's finding) fails the script.
"""

import argparse
import glob
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
DATA = os.path.join(ROOT, "..", "shared", "data")
EXTS = (".bvh", ".c3d", ".trc", ".amc", ".fbx", ".glb", ".gltf")


def arrays(usda):
    """Joints and markers of a .usda (the lengths of its SkelAnimation and Points arrays)."""
    from pxr import Usd, UsdGeom, UsdSkel

    stage = Usd.Stage.Open(usda)
    joints = markers = 0
    for p in stage.Traverse():
        if p.IsA(UsdSkel.Animation):
            joints = len(UsdSkel.Animation(p).GetJointsAttr().Get() or [])
        elif p.IsA(UsdGeom.Points):
            markers = len(p.GetAttribute("mocapseg:markerLabels").Get() or [])
    return joints, markers


def values(samples, joints, markers):
    return (samples.get("rotations", 0) + samples.get("translations", 0)) * joints + samples.get("points", 0) * markers


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bounds", default="0.001,0.005")
    ap.add_argument("--only", default="")
    ap.add_argument("--out", default=os.path.join(ROOT, "target", "keys_usd"))
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "mocapseg"))
    a = ap.parse_args()
    bounds = [float(b) for b in a.bounds.split(",")]
    os.makedirs(a.out, exist_ok=True)
    files = sorted(f for f in glob.glob(os.path.join(DATA, "*", "*")) if f.lower().endswith(EXTS))
    if a.only:
        files = [f for f in files if any(o in f for o in a.only.split(","))]
    rows = {b: [] for b in bounds}
    failed = 0
    for src in files:
        name = os.path.basename(src)
        dense = os.path.join(a.out, name + ".dense.usda")
        r = subprocess.run([a.bin, "convert", src, "-o", dense], capture_output=True, text=True)
        if r.returncode != 0:
            print(f"{name}: not converted: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}",
                  file=sys.stderr)
            continue
        joints, markers = arrays(dense)
        for b in bounds:
            sparse = os.path.join(a.out, f"{name}.{b:g}.usda")
            r = subprocess.run([a.bin, "convert", src, "-o", sparse, "--key-error", str(b)], capture_output=True, text=True)
            if r.returncode != 0:
                print(f"{name} at {b:g}: {r.stderr.strip()}", file=sys.stderr)
                failed += 1
                continue
            c = subprocess.run([sys.executable, os.path.join(HERE, "check_usd_keys.py"), dense, sparse, "--bound", str(b),
                                "--json"], capture_output=True, text=True)
            lines = c.stdout.strip().splitlines()
            try:
                s = json.loads(lines[-1])
            except (IndexError, json.JSONDecodeError):
                print(f"{name} at {b:g}: check_usd_keys printed no summary: {c.stdout}{c.stderr}", file=sys.stderr)
                failed += 1
                continue
            if c.returncode != 0:
                print(f"{name} at {b:g}: check failed:\n{c.stdout}", file=sys.stderr)
                failed += 1
            rows[b].append({
                "take": name, "frames": s["frames"],
                "dense": values(s["dense_samples"], joints, markers),
                "sparse": values(s["sparse_samples"], joints, markers),
                "samples": s["sparse_samples"], "dense_samples": s["dense_samples"],
                "bytes": os.path.getsize(sparse), "dense_bytes": os.path.getsize(dense),
                "worst": max(s["worst"]["usd"], s["worst"]["own"]),
            })
    for b in bounds:
        print(f"\n| D = {b * 1e3:g} mm | frames | time samples (dense → sparse) | values | of dense | bytes (dense → sparse) | of dense | worst mm |")
        print("|---|---:|---|---:|---:|---:|---:|---:|")
        tv = td = tb = tbd = 0
        for x in rows[b]:
            samples = ", ".join(f"{k} {x['dense_samples'][k]:,} → {v:,}" for k, v in x["samples"].items())
            print(f"| {x['take']} | {x['frames']:,} | {samples} | {x['sparse']:,} | {x['sparse'] / max(1, x['dense']):.2f} | "
                  f"{x['dense_bytes']:,} → {x['bytes']:,} | {x['bytes'] / x['dense_bytes']:.2f} | {x['worst'] * 1e3:.3f} |")
            tv, td, tb, tbd = tv + x["sparse"], td + x["dense"], tb + x["bytes"], tbd + x["dense_bytes"]
        if rows[b]:
            print(f"| all {len(rows[b])} | | | {tv:,} | {tv / max(1, td):.2f} | {tbd:,} → {tb:,} | {tb / max(1, tbd):.2f} | |")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
