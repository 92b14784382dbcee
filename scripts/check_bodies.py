#!/usr/bin/env python3
"""No body is blind, on every real file, with the defaults: `mocapseg segment --episodes --json` (nothing else
on the command line) must finish on every BVH and C3D given, and every joint or marker that moves, measured
independently of mocapseg, must be part of a body whose segmentation is not "1 segment, error exactly 0".

The independent motion measures:
- BVH: the file's own channel values, parsed here (not by mocapseg): a joint with children or an end site
  whose rotation channels span more than 0.5 degree over the take moves. Its body (named as the joint) must
  exist and must not be blind.
- C3D: the marker positions as ezc3d reads them (py-c3d where ezc3d cannot: MIPS files), valid where the
  residual is >= 0: a marker that gets more than 1 cm from its first valid position moves. Model outputs
  (POINT:ANGLES, FORCES, MOMENTS, POWERS, REACTIONS, SCALARS, or labels ending in Angles, Force, Moment,
  Power) are not markers. A moving marker must belong to a body that is not blind, or be named in the
  annotation's warnings.

Prints one line per file and a summary line; exits 1 on the first kind of failure found in any file.
Usage: .venv/bin/python scripts/check_bodies.py [--bin PATH] FILE...
"""
import argparse
import json
import os
import re
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from compare_c3d import read_ezc3d, read_pyc3d  # noqa: E402

import ezc3d  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROT_DEGREES = 0.5
MOVE_METRES = 0.01


def bvh_moving_joints(path):
    """Names of joints with a child or end site whose rotation channels span > ROT_DEGREES."""
    tokens = open(path, encoding="latin-1").read().split()
    i = 0
    joints = []  # (name, [channel names], has_children)
    stack = []
    while i < len(tokens):
        t = tokens[i]
        if t in ("ROOT", "JOINT"):
            name = tokens[i + 1]
            if stack:
                joints[stack[-1]][2] = True
            joints.append([name, [], False])
            pending = len(joints) - 1
            i += 2
            continue
        if t == "End":
            if stack:
                joints[stack[-1]][2] = True
            stack.append(None)
            i += 2
            continue
        if t == "{":
            if stack and stack[-1] is None and tokens[i - 2] == "End":
                pass
            elif tokens[i - 2] in ("ROOT", "JOINT"):
                stack.append(pending)
            i += 1
            continue
        if t == "}":
            stack.pop()
            i += 1
            continue
        if t == "CHANNELS":
            n = int(tokens[i + 1])
            joints[stack[-1]][1] = tokens[i + 2 : i + 2 + n]
            i += 2 + n
            continue
        if t == "MOTION":
            break
        i += 1
    # MOTION / Frames: N / Frame Time: x / values
    j = tokens.index("MOTION", i)
    frames = int(tokens[j + 2])
    values = tokens[j + 6 :]
    width = sum(len(c) for _, c, _ in joints)
    data = np.array(values[: frames * width], dtype=np.float64).reshape(frames, width)
    moving = []
    col = 0
    for name, chans, has_children in joints:
        rot = [col + k for k, c in enumerate(chans) if c.lower().endswith("rotation")]
        col += len(chans)
        if has_children and rot:
            span = np.ptp(data[:, rot], axis=0).max() if frames else 0.0
            if span > ROT_DEGREES:
                moving.append(name)
    return moving


def c3d_units(path):
    """(metres per unit or None, the POINT group as a dict of name -> {"value": [...]})."""
    scale = {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254}
    try:  # ezc3d's lenient mode crashes the process on some damaged files: strict only
        e = ezc3d.c3d(path)
        u = e["parameters"]["POINT"].get("UNITS", {}).get("value", [""])
        return scale.get((u[0] if u else "").strip().lower()), e["parameters"]["POINT"]
    except Exception:  # noqa: BLE001
        pass
    try:
        import c3d as pyc3d

        with open(path, "rb") as h:
            r = pyc3d.Reader(h)
            g = r.get("POINT")
            point = {}
            for k in ("UNITS", "ANGLES", "FORCES", "MOMENTS", "POWERS", "REACTIONS", "SCALARS"):
                p = g.get(k) if g is not None else None
                if p is not None:
                    point[k] = {"value": list(p.string_array) if p.dimensions and len(p.dimensions) > 1 else [p.string_value]}
            u = point.get("UNITS", {}).get("value", [""])
            return scale.get((u[0] if u else "").strip().lower()), point
    except Exception:  # noqa: BLE001
        return None, {}


def c3d_moving_markers(path):
    d, _ = read_ezc3d(path)
    if d is None or d["pos"].shape[1] == 0:  # ezc3d takes the point count from parameters only
        d, err = read_pyc3d(path)
        if d is None:
            raise RuntimeError(f"neither ezc3d nor py-c3d reads it: {err}")
    scale, point = c3d_units(path)
    pos, valid, labels = d["pos"], d["valid"], d["labels"]
    if scale is None:  # no POINT:UNITS: mm when the coordinates are person-sized in mm
        v = np.abs(pos[valid]) if valid.any() else np.zeros(1)
        scale = 0.001 if np.percentile(v, 95) > 10 else 1.0
    listed = set()
    for k in ("ANGLES", "FORCES", "MOMENTS", "POWERS", "REACTIONS", "SCALARS"):
        for s in point.get(k, {}).get("value", []) or []:
            listed.add(s.strip().split(":")[-1].upper())
    out = []
    for m, label in enumerate(labels):
        key = label.split(":")[-1].strip().upper()
        if key in listed or re.search(r".(ANGLES?|FORCES?|MOMENTS?|POWERS?)$", key):
            continue
        ok = valid[:, m]
        if not ok.any():
            continue
        p = pos[ok, m] * scale
        if np.linalg.norm(p - p[0], axis=1).max() > MOVE_METRES:
            out.append(label)
    return out


def blind(b):
    return len(b["segments"]) == 1 and b["total_error"] == 0.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "mocapseg"))
    ap.add_argument("files", nargs="+")
    a = ap.parse_args()
    problems = []
    totals = {"files": 0, "bodies": 0, "moving": 0, "warned": 0, "unjudged": 0}
    for path in a.files:
        name = os.path.basename(path)
        r = subprocess.run([a.bin, "segment", path, "--episodes", "--json"], capture_output=True, text=True)
        if r.returncode != 0:
            problems.append(f"{name}: segment with defaults failed: {r.stderr.strip().splitlines()[-1:]}")
            print(problems[-1])
            continue
        doc = json.loads(r.stdout)
        bodies = doc["bodies"]
        warnings = " ".join(w["message"] for w in doc.get("warnings", []))
        totals["files"] += 1
        totals["bodies"] += len(bodies)
        totals["warned"] += len(doc.get("warnings", []))
        bad = [b["name"] for b in bodies if blind(b) and b["model"] != "translation"]
        if path.lower().endswith(".bvh"):
            moving = bvh_moving_joints(path)
            by_name = {b["name"]: b for b in bodies}
            for j in moving:
                b = by_name.get(j)
                if b is None:
                    bad.append(f"{j} (rotates, no body)")
                elif blind(b):
                    bad.append(f"{j} (rotates, blind)")
        else:
            try:
                moving = c3d_moving_markers(path)
            except RuntimeError as e:  # no independent reader takes it: say so, count it, do not judge it
                print(f"{name}: {len(bodies)} bodies; not judged: {e}")
                totals["unjudged"] += 1
                continue
            for mk in moving:
                holders = [b for b in bodies if mk in b["markers"]]
                if not holders and mk not in warnings:
                    bad.append(f"{mk} (moves, in no body)")
                bad += [f"{b['name']} (holds moving {mk}, blind)" for b in holders if blind(b)]
        totals["moving"] += len(moving)
        bad = sorted(set(bad))
        status = "ok" if not bad else "BLIND: " + ", ".join(bad[:6])
        print(f"{name}: {len(bodies)} bodies, {len(moving)} moving joints/markers, {len(doc.get('warnings', []))} warnings: {status}")
        if bad:
            problems.append(f"{name}: {', '.join(bad)}")
    print(
        f"check_bodies: {totals['files']} of {len(a.files)} files segmented with the defaults, {totals['bodies']} bodies, "
        f"{totals['moving']} moving joints/markers measured independently, {len(problems)} files with a blind or missing body, {totals['unjudged']} not judged (no independent reader)"
    )
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
