#!/usr/bin/env python3
"""Hold a sparse-key .usda (`mocapseg convert IN -o OUT.usda --key-error D`) to its bound, read by usd-core.

    check_usd_keys.py DENSE.usda SPARSE.usda --bound D [--json]

DENSE is the key-per-frame export of the same input. At every frame of DENSE, every joint's world position
and every marker's position in SPARSE must lie within D metres of DENSE's, read two ways:
  - usd-core's own reading: UsdSkel (SkeletonQuery.ComputeJointWorldTransforms, which interpolates the
    SkelAnimation's time samples as USD does: slerp for quaternions, lerp for vectors) and the Points
    prim's points and ids read at the frame (USD interpolates points between samples of one length and
    holds them otherwise, and holds ids);
  - this script's own: the authored time samples only (Attribute.Get at each authored time), interpolated
    here (slerp of the bracketing rotation samples, the short way; lerp of translations; points lerped
    between samples of one length, held otherwise; ids held), posed by its own forward kinematics over
    the joints' paths.
The visible markers (ids) at every frame must equal DENSE's. SPARSE must also pass scripts/check_usd.py's
checks (every UsdValidation validator, no error and no warning, arrays sized right at every sample) and
have no more time samples than DENSE on any attribute.

Prints one line per problem and a summary; with --json, one JSON object: frames, worst errors (usd, own),
time samples of rotations, translations and points in each file, errors, warnings.
Exit 0 when within the bound and clean, 1 otherwise, 2 on usage.
"""

import argparse
import json
import os
import sys

import numpy as np
from pxr import Usd, UsdGeom, UsdSkel, UsdValidation

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import check_usd  # noqa: E402


def prims(stage, kind):
    return [p for p in stage.Traverse() if p.IsA(kind)]


def authored(attr):
    """(times, values) of the authored time samples, values as float64 arrays (quaternions as x, y, z, w)."""
    times = list(attr.GetTimeSamples())
    values = []
    for t in times:
        v = attr.Get(t)
        if v and hasattr(v[0], "GetReal"):
            values.append(np.array([[*q.GetImaginary(), q.GetReal()] for q in v], dtype=np.float64))
        else:
            values.append(np.asarray(v, dtype=np.float64).reshape(len(v), -1) if len(v) else np.zeros((0, 3)))
    return times, values


def bracket(times, f):
    """Indices (a, b) of the samples around time f, and the fraction u; a == b when f is a sample."""
    k = np.searchsorted(times, f, side="right") - 1
    k = max(k, 0)
    if times[k] == f or k + 1 >= len(times):
        return k, k, 0.0
    return k, k + 1, (f - times[k]) / (times[k + 1] - times[k])


def slerp(a, b, u):
    """Row-wise slerp of unit quaternions (x, y, z, w), the short way, normalised."""
    dot = np.sum(a * b, axis=1)
    b = np.where(dot[:, None] < 0, -b, b)
    dot = np.clip(np.abs(dot), -1.0, 1.0)
    theta = np.arccos(dot)
    s = np.sin(theta)
    small = s < 1e-9
    wa = np.where(small, 1.0 - u, np.sin((1.0 - u) * theta) / np.where(small, 1.0, s))
    wb = np.where(small, u, np.sin(u * theta) / np.where(small, 1.0, s))
    q = wa[:, None] * a + wb[:, None] * b
    return q / np.linalg.norm(q, axis=1)[:, None]


def matrices(q):
    """Rotation matrices (column vectors) of unit quaternions (x, y, z, w)."""
    q = q / np.linalg.norm(q, axis=1)[:, None]
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
        ],
        axis=1,
    )


def own_fk(parents, rot, trans):
    r = matrices(rot)
    wr = np.zeros_like(r)
    wp = np.zeros_like(trans)
    for j, p in enumerate(parents):
        if p < 0:
            wr[j], wp[j] = r[j], trans[j]
        else:
            wr[j] = wr[p] @ r[j]
            wp[j] = wp[p] + wr[p] @ trans[j]
    return wp


class Skel:
    """One file's skeleton: usd-core's world positions and the script's own, at a frame."""

    def __init__(self, stage):
        skel = UsdSkel.Skeleton(prims(stage, UsdSkel.Skeleton)[0])
        self.query = UsdSkel.Cache().GetSkelQuery(skel)
        anim = UsdSkel.Animation(prims(stage, UsdSkel.Animation)[0])
        joints = skel.GetJointsAttr().Get()
        if list(anim.GetJointsAttr().Get()) != list(joints):
            raise ValueError("the animation's joints are not the skeleton's, in order")
        self.parents = list(UsdSkel.Topology(joints).GetParentIndices())
        self.rt, self.rv = authored(anim.GetRotationsAttr())
        self.tt, self.tv = authored(anim.GetTranslationsAttr())
        self.xf = UsdGeom.XformCache()

    def usd(self, f):
        self.xf.SetTime(Usd.TimeCode(f))
        return np.asarray(self.query.ComputeJointWorldTransforms(self.xf))[:, 3, :3]

    def own(self, f):
        a, b, u = bracket(self.rt, f)
        rot = self.rv[a] if a == b else slerp(self.rv[a], self.rv[b], u)
        a, b, u = bracket(self.tt, f)
        trans = self.tv[a] if a == b else self.tv[a] + u * (self.tv[b] - self.tv[a])
        return own_fk(self.parents, rot, trans)


class Points:
    """One file's markers: (ids, points) read by usd-core and by the script, at a frame."""

    def __init__(self, stage):
        self.p = UsdGeom.Points(prims(stage, UsdGeom.Points)[0])
        self.pt, self.pv = authored(self.p.GetPointsAttr())
        self.it, iv = authored(self.p.GetIdsAttr())
        self.iv = [list(v.astype(np.int64).ravel()) for v in iv]

    def usd(self, f):
        t = Usd.TimeCode(f)
        ids = list(self.p.GetIdsAttr().Get(t) or [])
        return ids, np.asarray(self.p.GetPointsAttr().Get(t) or [], dtype=np.float64).reshape(-1, 3)

    def own(self, f):
        k = max(np.searchsorted(self.it, f, side="right") - 1, 0)
        ids = self.iv[k]
        a, b, u = bracket(self.pt, f)
        if a == b or len(self.pv[a]) != len(self.pv[b]):
            return ids, self.pv[a]
        return ids, self.pv[a] + u * (self.pv[b] - self.pv[a])


def counts(stage):
    out = {}
    for kind, name in ((UsdSkel.Animation, "rotations"), (UsdSkel.Animation, "translations"), (UsdGeom.Points, "points")):
        for p in prims(stage, kind):
            out[name] = p.GetAttribute(name).GetNumTimeSamples()
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dense")
    ap.add_argument("sparse")
    ap.add_argument("--bound", type=float, required=True, help="metres")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    rep, _ = check_usd.check_file(args.sparse, None, 0.0, validators)
    errors, warnings = rep.errors, rep.warnings

    def problem(msg):
        nonlocal errors
        errors += 1
        print(f"{args.sparse}: error: {msg}")

    dense, sparse = Usd.Stage.Open(args.dense), Usd.Stage.Open(args.sparse)
    start, end = int(dense.GetStartTimeCode()), int(dense.GetEndTimeCode())
    if (sparse.GetStartTimeCode(), sparse.GetEndTimeCode()) != (dense.GetStartTimeCode(), dense.GetEndTimeCode()):
        problem("start and end time codes differ from the dense file's")
    cd, cs = counts(dense), counts(sparse)
    for name, n in cs.items():
        if n > cd.get(name, 0):
            problem(f"{name}: {n} time samples, more than the dense file's {cd.get(name, 0)}")
    worst = {"usd": 0.0, "own": 0.0}
    if prims(dense, UsdSkel.Skeleton):
        d, s = Skel(dense), Skel(sparse)
        for f in range(start, end + 1):
            want = d.usd(f)
            if len(d.rt) == end - start + 1:
                # the dense file has a sample at every frame: the script's reading of it is exact
                mine = d.own(f)
                worst["dense own vs usd"] = max(worst.get("dense own vs usd", 0.0), float(np.max(np.linalg.norm(mine - want, axis=1))))
            worst["usd"] = max(worst["usd"], float(np.max(np.linalg.norm(s.usd(f) - want, axis=1))))
            worst["own"] = max(worst["own"], float(np.max(np.linalg.norm(s.own(f) - want, axis=1))))
    if prims(dense, UsdGeom.Points):
        d, s = Points(dense), Points(sparse)
        for f in range(start, end + 1):
            want_ids, want = d.usd(f)
            for how in ("usd", "own"):
                ids, got = s.usd(f) if how == "usd" else s.own(f)
                if ids != want_ids:
                    problem(f"frame {f} ({how}): visible markers {ids[:8]}... differ from the dense file's {want_ids[:8]}...")
                    break
                if len(ids):
                    worst[how] = max(worst[how], float(np.max(np.linalg.norm(got - want, axis=1))))
    for how in ("usd", "own"):
        if worst[how] > args.bound:
            problem(f"worst position error ({how} reading) {worst[how]:.6g} m > {args.bound:g} m")
    summary = {
        "frames": end - start + 1,
        "worst": worst,
        "dense_samples": cd,
        "sparse_samples": cs,
        "errors": errors,
        "warnings": warnings,
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(
            f"{args.sparse}: {end - start + 1} frames, worst {worst['usd'] * 1e3:.4f} mm (usd), "
            f"{worst['own'] * 1e3:.4f} mm (own), samples {cs} against {cd}; {errors} errors, {warnings} warnings"
        )
    return 1 if errors or warnings else 0


if __name__ == "__main__":
    sys.exit(main())
