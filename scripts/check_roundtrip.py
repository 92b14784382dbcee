#!/usr/bin/env python3
"""Round trip of a converted corpus, judged by the Python ecosystem's readers.

Usage: .venv/bin/python scripts/check_roundtrip.py [--tolerance M] [--bin PATH] OUT_DIR

OUT_DIR is what scripts/check_corpus.sh writes: `mocapseg batch` outputs under OUT_DIR/{glb,gltf,usda} and
their reports OUT_DIR/{glb,gltf,usda}.json (input -> output). The expected positions come from the Rust side,
from the Take's own forward kinematics (examples/take_positions --npy, one process for every input):
PREFIX.joints.npy (float32 [frame][joint, then end sites][3]) and PREFIX.markers.npy (float32
[frame][marker][3], NaN for a gap), written under OUT_DIR/expect.

  - every .glb / .gltf: loaded with pygltflib, every channel of the first animation read at its own keys by
    index (the writer keys every frame: no interpolation), world transforms by forward kinematics over the
    node hierarchy; joints and end sites (mapped by the writer's extras.mocapseg tags) against the expected
    joints, markers against the expected markers; a marker's scale must be 0 exactly at a gap and 1 elsewhere;
  - every .usda: scripts/check_usd.py's checks (UsdValidation, structure) and its UsdSkel round trip against
    the same arrays, in this process.

Prints one line per file with a problem, a line per format, and
`N files: worst joint error X m, worst marker error Y m, gaps identical in K/M`; exits 1 on any problem or any
error above --tolerance (1e-5 m; for a file whose coordinates reach past 20 m, 4 float32 steps at its
largest coordinate), 2 on usage.
"""
import argparse
import json
import os
import subprocess
import sys
import urllib.parse

import numpy as np
from pygltflib import GLTF2

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_usd  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

COMPONENTS = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def file_tolerance(expected, tol):
    """The tolerance for one file: --tolerance, or 4 float32 steps at the file's largest coordinate when
    that is coarser (a 65 m Khronos Fox stores positions 7.6e-6 m apart)."""
    extent = max((float(np.nanmax(np.abs(v))) for v in expected.values() if v.size and np.isfinite(v).any()), default=0.0)
    return max(tol, 4 * extent * 2.0**-23)


def load_expected(prefix):
    out = {}
    for key in ("joints", "markers"):
        path = f"{prefix}.{key}.npy"
        if os.path.exists(path):
            out[key] = np.load(path).astype(np.float64)
    return out


class Gltf:
    def __init__(self, path):
        self.g = GLTF2().load(path)
        self.buffers = []
        for b in self.g.buffers:
            if b.uri is None:
                self.buffers.append(self.g.binary_blob())
            else:
                with open(os.path.join(os.path.dirname(path), urllib.parse.unquote(b.uri)), "rb") as fh:
                    self.buffers.append(fh.read())

    def accessor(self, index):
        a = self.g.accessors[index]
        dtype, width = np.dtype(COMPONENTS[a.componentType]), WIDTH[a.type]
        view = self.g.bufferViews[a.bufferView]
        data = self.buffers[view.buffer]
        start = (view.byteOffset or 0) + (a.byteOffset or 0)
        stride = view.byteStride or dtype.itemsize * width
        rows = np.ndarray((a.count, width), dtype=dtype.newbyteorder("<"), buffer=data, offset=start,
                          strides=(stride, dtype.itemsize))
        out = rows.astype(np.float64)
        if a.normalized:
            out /= np.iinfo(dtype).max
        return out


def quat_matrices(q):
    """(F, 4) x, y, z, w -> (F, 3, 3)."""
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    x, y, z, w = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


def check_gltf(path, expected, rate, frames, tol):
    """Returns (problems, worst joint, worst marker, gaps identical or None)."""
    problems = []
    f = Gltf(path)
    g = f.g
    n_frames = max(frames, 1)
    # Local TRS of every node at every key (static values where no channel).
    T = np.zeros((len(g.nodes), n_frames, 3))
    R = np.zeros((len(g.nodes), n_frames, 4))
    S = np.ones((len(g.nodes), n_frames, 3))
    R[..., 3] = 1.0
    for i, n in enumerate(g.nodes):
        if n.matrix is not None and n.matrix != [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]:
            problems.append(f"node {i} has a matrix")
        if n.translation is not None:
            T[i] = n.translation
        if n.rotation is not None:
            R[i] = n.rotation
        if n.scale is not None:
            S[i] = n.scale
    if g.animations and frames > 0:
        anim = g.animations[0]
        for c in anim.channels:
            s = anim.samplers[c.sampler]
            times = f.accessor(s.input)[:, 0]
            values = f.accessor(s.output)
            if len(times) != frames or len(values) != frames:
                problems.append(f"channel {c.target.path} of node {c.target.node}: {len(times)} keys, {frames} frames")
                continue
            want = (np.arange(frames) / rate).astype(np.float32).astype(np.float64)
            if np.max(np.abs(times - want)) > np.spacing(np.float32(max(want[-1], 1.0))):
                problems.append(f"channel keys are not at frame times (worst {np.max(np.abs(times - want)):.3g} s)")
            {"translation": T, "rotation": R, "scale": S}[c.target.path][c.target.node] = values
    # World matrices by FK from the default scene's roots.
    local = np.zeros((len(g.nodes), n_frames, 4, 4))
    local[:, :, :3, :3] = quat_matrices(R.reshape(-1, 4)).reshape(len(g.nodes), n_frames, 3, 3) * S[:, :, None, :]
    local[:, :, :3, 3] = T
    local[:, :, 3, 3] = 1.0
    world = [None] * len(g.nodes)
    stack = [(r, None) for r in g.scenes[g.scene or 0].nodes]
    while stack:
        i, parent = stack.pop()
        world[i] = local[i] if parent is None else np.matmul(world[parent], local[i])
        stack.extend((c, i) for c in (g.nodes[i].children or []))
    # Joint / end-site / marker nodes by tag.
    joint, sites, marker = {}, {}, {}
    for i, n in enumerate(g.nodes):
        tag = (n.extras or {}).get("mocapseg", {}) if isinstance(n.extras, dict) else {}
        if "joint" in tag:
            joint[tag["joint"]] = i
        elif "end_site" in tag:
            sites[tuple(tag["end_site"])] = i
        elif "marker" in tag:
            marker[tag["marker"]] = i
    worst_j = worst_m = 0.0
    gaps_ok = None
    if "joints" in expected:
        exp = expected["joints"]
        order = [joint.get(j) for j in range(len(joint))]
        per_joint = {}
        for (j, k) in sites:
            per_joint[j] = max(per_joint.get(j, 0), k + 1)
        for j in range(len(joint)):
            order += [sites.get((j, k)) for k in range(per_joint.get(j, 0))]
        if None in order or exp.shape[1] != len(order) or exp.shape[0] != frames:
            problems.append(f"{len(order)} joint and end-site nodes, expected {exp.shape}")
        elif frames:
            got = np.stack([world[n][:, :3, 3] for n in order], axis=1)
            worst_j = float(np.max(np.linalg.norm(got - exp, axis=2)))
    if "markers" in expected:
        exp = expected["markers"]
        if exp.shape[1] != len(marker) or exp.shape[0] != frames:
            problems.append(f"{len(marker)} marker nodes, expected {exp.shape}")
        elif frames and exp.shape[1]:
            nodes = [marker[k] for k in range(exp.shape[1])]
            got = np.stack([world[n][:, :3, 3] for n in nodes], axis=1)
            scale = np.stack([S[n] for n in nodes], axis=1)
            gap = np.isnan(exp).any(axis=2)
            hidden = (scale == 0.0).all(axis=2)
            shown = (scale == 1.0).all(axis=2)
            gaps_ok = bool(np.array_equal(gap, hidden) and np.array_equal(~gap, shown))
            if not gaps_ok:
                problems.append(f"{int((gap != hidden).sum())} samples where visibility differs from validity")
            if (~gap).any():
                worst_m = float(np.max(np.linalg.norm(got[~gap] - exp[~gap], axis=1)))
        else:
            gaps_ok = True
    for what, w in (("joint", worst_j), ("marker", worst_m)):
        if w > tol:
            problems.append(f"worst {what} error {w:.3g} m > {tol:g} m")
    return problems, worst_j, worst_m, gaps_ok


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out_dir")
    ap.add_argument("--tolerance", type=float, default=1e-5)
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "examples", "take_positions"))
    a = ap.parse_args()
    jobs = {}
    for ext in ("glb", "gltf", "usda"):
        report = os.path.join(a.out_dir, f"{ext}.json")
        if not os.path.exists(report):
            continue
        with open(report) as fh:
            for r in json.load(fh):
                if r["ok"]:
                    rel = os.path.relpath(r["output"], os.path.join(a.out_dir, ext))
                    prefix = os.path.join(a.out_dir, "expect", os.path.splitext(rel)[0])
                    jobs.setdefault(ext, []).append((r["input"], r["output"], prefix))
    if not jobs:
        ap.error(f"no batch reports in {a.out_dir}")
    pairs = sorted({(i, p) for js in jobs.values() for i, _, p in js})
    subprocess.run([a.bin, "--npy"] + [x for pair in pairs for x in pair], check=True)

    failed = 0
    files = 0
    worst_j = worst_m = 0.0
    gaps_same = gaps_files = 0
    for ext in ("glb", "gltf"):
        wj = wm = 0.0
        bad = 0
        for inp, out, prefix in jobs.get(ext, []):
            exp = load_expected(prefix)
            # Rate and frame count as the writer recorded them (scene extras), checked against the arrays.
            g = GLTF2().load(out)
            take = (g.scenes[g.scene or 0].extras or {}).get("mocapseg", {}).get("take", {})
            frames, rate = int(take.get("frames", 0)), float(take.get("frame_rate", 1.0))
            try:
                problems, j, m, gaps = check_gltf(out, exp, rate, frames, file_tolerance(exp, a.tolerance))
            except Exception as e:  # noqa: BLE001 - a file pygltflib cannot read is a failure, reported
                problems, j, m, gaps = [f"{type(e).__name__}: {e}"], 0.0, 0.0, False
            for p in problems:
                print(f"{out}: {p}")
            bad += bool(problems)
            wj, wm = max(wj, j), max(wm, m)
            if gaps is not None:
                gaps_files += 1
                gaps_same += gaps
            files += 1
        if jobs.get(ext):
            print(f"{ext}: {len(jobs[ext])} files, {bad} failed; worst joint error {wj:.3g} m, worst marker error {wm:.3g} m")
        failed += bad
        worst_j, worst_m = max(worst_j, wj), max(worst_m, wm)

    usda = jobs.get("usda", [])
    if usda:
        validators = check_usd.UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
        errors = warnings = 0
        wj = wm = 0.0
        for inp, out, prefix in usda:
            exp = load_expected(prefix)
            rep, info = check_usd.check_file(out, exp, file_tolerance(exp, a.tolerance), validators)
            errors += rep.errors
            warnings += rep.warnings
            failed += bool(rep.errors or rep.warnings)
            if info["worst"] is not None:
                wj, wm = max(wj, info["worst"]["joints"]), max(wm, info["worst"]["markers"])
            if "markers" in exp:
                # check_usd fails the file when a frame's ids differ from the expected valid markers.
                gaps_files += 1
                gaps_same += not any("ids" in line for line in rep.messages)
            files += 1
        print(f"usda: {len(usda)} files, {errors} errors, {warnings} warnings ({len(validators)} validators); "
              f"worst joint error {wj:.3g} m, worst marker error {wm:.3g} m")
        worst_j, worst_m = max(worst_j, wj), max(worst_m, wm)

    print(f"{files} files: worst joint error {worst_j:.3g} m, worst marker error {worst_m:.3g} m, "
          f"gaps identical in {gaps_same}/{gaps_files}" + (f"; {failed} FAILED" if failed else ""))
    # each file was held to its own tolerance (file_tolerance) above
    return 1 if failed or gaps_same != gaps_files else 0


if __name__ == "__main__":
    sys.exit(main())
