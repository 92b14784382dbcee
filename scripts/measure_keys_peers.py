#!/usr/bin/env python3
"""Sparse keys beside the peers, on every take of a data folder, at each bound D:

    measure_keys_peers.py [--data ../shared/data] [--out target/keys_peers] [--bounds 0.001,0.005]
                          [--only SUBSTRING] [--bin target/release/mocapseg]

For every take (BVH, C3D, TRC, ASF/AMC, FBX, glTF; library/ left out): mocapseg's key-per-frame GLB, then
- mocapseg `convert --key-error D`;
- gltf-transform 4.5.1 `resample --tolerance T` over a sweep of T, and gltfpack 1.3.0 `-af N` over a
  sweep of N (with -kn so the named joint and marker nodes stay, and its finest quantization, -at 24
  -ar 16 -as 24, so that quantization is not what misses D), each on the dense GLB; for each D the setting
  with the fewest keys whose worst error is within D.
Every file is measured by scripts/measure_keys.py's own sampler (pygltflib, the spec's interpolation,
forward kinematics, every node's world position at every source frame against the dense GLB). Prints a
Markdown table per D and writes every row to OUT/rows.jsonl.
"""

import argparse
import json
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import measure_keys  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOLERANCES = [1e-2, 5e-3, 2e-3, 1e-3, 5e-4, 2e-4, 1e-4, 5e-5, 2e-5, 1e-5, 1e-6]
RATES = [5, 10, 15, 24, 30, 60, 120, 0]


def takes(data):
    out = []
    for sub, exts in [("bvh", (".bvh",)), ("c3d", (".c3d",)), ("trc", (".trc",)), ("asfamc", (".amc",)),
                      ("fbx", (".fbx",)), ("gltf", (".glb", ".gltf"))]:
        d = os.path.join(data, sub)
        for name in sorted(os.listdir(d)):
            p = os.path.join(d, name)
            if os.path.isdir(p):
                for inner in sorted(os.listdir(p)):
                    if inner.endswith(exts):
                        out.append(os.path.join(p, inner))
            elif name.endswith(exts):
                out.append(p)
    return out


def run(cmd):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    return r.returncode, time.perf_counter() - t0, (r.stderr or r.stdout).strip().splitlines()[-1:] or [""]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default=os.path.join(ROOT, "../shared/data"))
    ap.add_argument("--out", default=os.path.join(ROOT, "target/keys_peers"))
    ap.add_argument("--bounds", default="0.001,0.005")
    ap.add_argument("--only", default="")
    ap.add_argument("--bin", default=os.path.join(ROOT, "target/release/mocapseg"))
    a = ap.parse_args()
    bounds = [float(x) for x in a.bounds.split(",")]
    os.makedirs(a.out, exist_ok=True)
    bin_dir = os.path.join(ROOT, "node_modules/.bin")
    rows_path = os.path.join(a.out, "rows.jsonl")
    results = []
    with open(rows_path, "w") as rows_file:
        for src in takes(a.data):
            if a.only and not any(o in src for o in a.only.split(",")):
                continue
            stem = os.path.basename(src).rsplit(".", 1)[0]
            dense = os.path.join(a.out, f"{stem}.dense.glb")
            code, _, msg = run([a.bin, "convert", src, "-o", dense])
            if code != 0:
                row = {"take": src, "refused": msg[0]}
                rows_file.write(json.dumps(row) + "\n")
                results.append(row)
                continue
            cache = {}
            dense_world = measure_keys.world_positions(dense)

            def measured(path, keep=False):
                # a peer's file is measured once and its figures kept beside it (a rerun for a new
                # mocapseg build measures only mocapseg's files again)
                memo = path + ".json"
                if path not in cache:
                    if keep and os.path.exists(memo) and os.path.getmtime(memo) >= os.path.getmtime(path):
                        with open(memo) as f:
                            cache[path] = json.load(f)
                    else:
                        cache[path] = compare(dense_world, path)
                        if keep:
                            with open(memo, "w") as f:
                                json.dump(cache[path], f)
                return cache[path]

            base = {"keys": dense_world[2], "bytes": dense_world[3]}
            if base["keys"] == 0:
                row = {"take": src, "refused": "no animation"}
                rows_file.write(json.dumps(row) + "\n")
                results.append(row)
                continue
            for d in bounds:
                row = {"take": src, "bound": d, "dense_keys": base["keys"], "dense_bytes": base["bytes"]}
                ours = os.path.join(a.out, f"{stem}.ours.{d}.glb")
                code, secs, msg = run([a.bin, "convert", src, "-o", ours, "--key-error", str(d)])
                if code == 0:
                    m = measured(ours)
                    row["ours"] = {"keys": m["keys"], "bytes": m["bytes"], "worst": m["worst_m"], "seconds": secs}
                else:
                    row["ours"] = {"error": msg[0]}
                # peers: from the fewest keys to the most, the first setting within d
                for peer, settings in [("gltf-transform", TOLERANCES), ("gltfpack", RATES)]:
                    best = None
                    for s in settings:
                        out = os.path.join(a.out, f"{stem}.{peer}.{s}.glb")
                        if not os.path.exists(out):
                            if peer == "gltf-transform":
                                cmd = [os.path.join(bin_dir, "gltf-transform"), "resample", dense, out, "--tolerance", str(s)]
                            else:
                                cmd = [os.path.join(bin_dir, "gltfpack"), "-i", dense, "-o", out, "-af", str(s),
                                       "-kn", "-at", "24", "-ar", "16", "-as", "24"]
                            code, _, msg = run(cmd)
                            if code != 0 or not os.path.exists(out):
                                continue
                        m = measured(out, keep=True)
                        if m["worst_m"] <= d and m.get("missing_nodes", 0) == 0:
                            # settings run from the fewest keys to the most: the first within d is the best
                            best = {"setting": s, "keys": m["keys"], "bytes": m["bytes"], "worst": m["worst_m"]}
                            break
                    row[peer] = best
                rows_file.write(json.dumps(row) + "\n")
                rows_file.flush()
                results.append(row)
                print(json.dumps(row), flush=True)
    table(results, bounds)


def compare(dense_world, path):
    dense, t = dense_world[0], dense_world[1]
    sparse, _, keys, size = measure_keys.world_positions(path, t)
    worst, missing = 0.0, 0
    for name, pos in dense.items():
        if name not in sparse:
            missing += 1
            continue
        worst = max(worst, float(measure_keys.np.max(measure_keys.np.linalg.norm(sparse[name] - pos, axis=1))))
    return {"file": path, "keys": keys, "bytes": size, "worst_m": worst, "missing_nodes": missing}


def table(results, bounds):
    for d in bounds:
        print(f"\n### D = {d * 1000:g} mm\n")
        print("| take | frames keys (dense) | ours keys | ours bytes | ours worst mm | gltf-transform (T) keys | bytes | "
              "gltfpack (-af) keys | bytes | ours / best peer keys |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        tot = {"dense": 0, "ours": 0, "peer": 0}
        for r in results:
            if r.get("bound") != d:
                continue
            o = r["ours"]
            peers = [(k, r[k]) for k in ("gltf-transform", "gltfpack") if r.get(k)]
            best = min(peers, key=lambda kv: kv[1]["keys"]) if peers else None

            def cell(p):
                return (f"{p['keys']} ({p['setting']})", str(p["bytes"])) if p else ("none within D", "")

            gt, gp = cell(r.get("gltf-transform")), cell(r.get("gltfpack"))
            ratio = f"{o['keys'] / best[1]['keys']:.2f}" if best and best[1]["keys"] and "keys" in o else ""
            if "keys" in o:
                print(f"| {os.path.basename(r['take'])} | {r['dense_keys']} | {o['keys']} | {o['bytes']} | "
                      f"{o['worst'] * 1000:.3f} | {gt[0]} | {gt[1]} | {gp[0]} | {gp[1]} | {ratio} |")
                tot["dense"] += r["dense_keys"]
                tot["ours"] += o["keys"]
                if best:
                    tot["peer"] += best[1]["keys"]
            else:
                print(f"| {os.path.basename(r['take'])} | {r['dense_keys']} | {o.get('error')} | | | {gt[0]} | {gt[1]} | "
                      f"{gp[0]} | {gp[1]} | |")
        print(f"\nTotals at {d * 1000:g} mm: dense {tot['dense']} keys, ours {tot['ours']}, best peer {tot['peer']}")
    refused = [r for r in results if "refused" in r]
    if refused:
        print("\nNot measured:")
        for r in refused:
            print(f"- {os.path.basename(r['take'])}: {r['refused']}")


if __name__ == "__main__":
    main()
