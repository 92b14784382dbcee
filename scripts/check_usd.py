#!/usr/bin/env python3
"""Check .usda files written by mocapseg with Pixar's usd-core (the oracle).

For each file:
  - open it (Tf errors and warnings raised while opening or checking are counted);
  - run every registered pxr.UsdValidation validator on the stage; errors and warnings fail the file
    (infos are printed only);
  - stage metadata: defaultPrim set, upAxis Y, metersPerUnit 1, timeCodesPerSecond == framesPerSecond;
  - every Skeleton: joints / bindTransforms / restTransforms agree, topology valid; every SkelAnimation:
    translations / rotations / scales have the joint count at every time sample (and in the default);
  - every Points prim: points / ids / widths agree in length at every time sample (widths: one value when
    constant, else one per point), extent bounds the points (grown by widths/2) at every time sample.

With --expect-json FILE (one per .usda, in order), a JSON object from the Rust side:
  {"joints": [frame][joint][3] world positions in metres (USD joint order), optional;
   "markers": [frame][marker] -> [x, y, z] or null for a gap, optional}
world joint transforms are computed with UsdSkel (SkeletonQuery.ComputeJointWorldTransforms at each time
code) and compared, and the markers' points/ids per time are compared; above --tolerance (1e-5 m) fails.
(`check_file` also takes the expectation as a dict of numpy arrays, NaN rows for gaps: how
scripts/check_roundtrip.py runs these checks over a whole corpus in one process.)

With --expect-annotation FILE (one per .usda, in order), the annotation document the file should carry
(mocapseg's Annotation as JSON):
  - customLayerData.mocapseg.annotation (a JSON string) must parse to a document equal to FILE's;
  - each body's attributes mocapseg:<id>:{primitive,symbol,segment,episode} are found by their customData
    (mocapseg:body = the name, mocapseg:bodyIndex = the index in `bodies`), all on one prim with one <id>,
    distinct between bodies; read at frame 0, the last frame, and every segment's and episode's first and
    last frame (and half a frame before its end, to see the value held), they must give the label (or ""),
    the symbol (or -1), the index of the segment and the id of the episode covering that frame (-1 when
    none; where ranges overlap, the one that started last);
  - a body on a Points prim has a UsdCollectionAPI:<id> that includes the prim, and
    mocapseg:<id>:markerIds are the ids of the markers whose labels the body lists;
  - the whole-body sequence, when present, the same way as mocapseg:wholeBody:* on the default prim (and
    no such attributes when absent); with activities, int mocapseg:wholeBody:activity read at frame 0, the
    last frame and every activity's first and last frame (and half a frame before its end) gives the id of
    the activity covering the frame (-1 outside any); without activities there is no such attribute.

Prints one line per problem and a summary `N files, E errors, W warnings` with the worst round-trip error.
Exit 0 when clean, 1 on any error or warning, 2 on usage.
"""

import argparse
import json
import math
import sys

import numpy as np
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdSkel, UsdValidation


class Report:
    def __init__(self, path):
        self.path = path
        self.errors = 0
        self.warnings = 0
        self.messages = []

    def error(self, msg):
        self.errors += 1
        self.messages.append(msg)
        print(f"{self.path}: error: {msg}")

    def warn(self, msg):
        self.warnings += 1
        print(f"{self.path}: warning: {msg}")


def sample_times(*attrs):
    """Union of the authored time samples; [Default] when none is time-sampled."""
    times = set()
    for a in attrs:
        if a and a.HasAuthoredValue():
            times.update(a.GetTimeSamples())
    if not times:
        return [Usd.TimeCode.Default()]
    return [Usd.TimeCode(t) for t in sorted(times)]


def get(attr, t):
    if not attr or not attr.HasAuthoredValue():
        return None
    return attr.Get(t)


def check_metadata(stage, rep):
    layer = stage.GetRootLayer()
    if not layer.defaultPrim or not stage.GetDefaultPrim():
        rep.error("no valid defaultPrim")
    for key in ("upAxis", "metersPerUnit", "timeCodesPerSecond", "framesPerSecond", "startTimeCode", "endTimeCode"):
        if not stage.HasAuthoredMetadata(key):
            rep.error(f"layer metadata {key} not authored")
    if UsdGeom.GetStageUpAxis(stage) != UsdGeom.Tokens.y:
        rep.error(f"upAxis is {UsdGeom.GetStageUpAxis(stage)}, expected Y")
    if UsdGeom.GetStageMetersPerUnit(stage) != 1.0:
        rep.error(f"metersPerUnit is {UsdGeom.GetStageMetersPerUnit(stage)}, expected 1")
    if stage.GetTimeCodesPerSecond() != stage.GetFramesPerSecond():
        rep.error("timeCodesPerSecond != framesPerSecond")


def check_skeleton(prim, rep):
    skel = UsdSkel.Skeleton(prim)
    joints = skel.GetJointsAttr().Get() or []
    n = len(joints)
    for name, attr in (("bindTransforms", skel.GetBindTransformsAttr()), ("restTransforms", skel.GetRestTransformsAttr())):
        v = attr.Get()
        if v is None or len(v) != n:
            rep.error(f"{prim.GetPath()}: {name} has {None if v is None else len(v)} entries for {n} joints")
    ok, why = UsdSkel.Topology(joints).Validate()
    if not ok:
        rep.error(f"{prim.GetPath()}: invalid topology: {why}")


def check_animation(prim, rep):
    anim = UsdSkel.Animation(prim)
    n = len(anim.GetJointsAttr().Get() or [])
    attrs = {
        "translations": anim.GetTranslationsAttr(),
        "rotations": anim.GetRotationsAttr(),
        "scales": anim.GetScalesAttr(),
    }
    samples = 0
    for name, attr in attrs.items():
        if not attr.HasAuthoredValue():
            rep.error(f"{prim.GetPath()}: {name} not authored")
            continue
        times = list(attr.GetTimeSamples())
        checks = [Usd.TimeCode(t) for t in times]
        if attr.Get(Usd.TimeCode.Default()) is not None or not times:
            checks.append(Usd.TimeCode.Default())
        for t in checks:
            v = attr.Get(t)
            samples += 1
            if v is None or len(v) != n:
                rep.error(f"{prim.GetPath()}.{name} at {t}: {None if v is None else len(v)} values for {n} joints")
                break
    return samples


def check_points(prim, rep):
    pts = UsdGeom.Points(prim)
    pa, ia, wa, ea = pts.GetPointsAttr(), pts.GetIdsAttr(), pts.GetWidthsAttr(), pts.GetExtentAttr()
    constant_widths = pts.GetWidthsInterpolation() == UsdGeom.Tokens.constant
    for t in sample_times(pa, ia, wa, ea):
        points = get(pa, t)
        if points is None:
            rep.error(f"{prim.GetPath()}: no points at {t}")
            return
        ids = get(ia, t)
        if ids is not None and len(ids) != len(points):
            rep.error(f"{prim.GetPath()}: {len(ids)} ids for {len(points)} points at {t}")
            return
        if ids is not None and len(set(ids)) != len(ids):
            rep.error(f"{prim.GetPath()}: duplicate ids at {t}")
            return
        widths = get(wa, t)
        half = np.zeros(len(points))
        if widths is not None:
            want = 1 if constant_widths else len(points)
            if len(widths) != want:
                rep.error(f"{prim.GetPath()}: {len(widths)} widths for {len(points)} points at {t}")
                return
            half = np.full(len(points), widths[0] / 2) if constant_widths else np.asarray(widths) / 2
        extent = get(ea, t)
        if extent is None or len(extent) != 2:
            rep.error(f"{prim.GetPath()}: extent missing or malformed at {t}")
            return
        if len(points):
            p = np.asarray(points, dtype=np.float64)
            lo, hi = np.asarray(extent[0], dtype=np.float64), np.asarray(extent[1], dtype=np.float64)
            # float32 slack: extent = point -/+ half width, each rounded once.
            slack = 1e-6 * (1 + np.abs(p))
            if np.any(p - half[:, None] < lo - slack) or np.any(p + half[:, None] > hi + slack):
                rep.error(f"{prim.GetPath()}: extent {list(extent)} does not bound the points at {t}")
                return


def check_bounds(stage, rep):
    """What a viewer does first: the default prim's world bound at the first, middle and last time."""
    prim = stage.GetDefaultPrim()
    if not prim:
        return
    start, end = stage.GetStartTimeCode(), stage.GetEndTimeCode()
    for t in sorted({start, math.floor((start + end) / 2), end}):
        cache = UsdGeom.BBoxCache(Usd.TimeCode(t), [UsdGeom.Tokens.default_], useExtentsHint=False)
        box = cache.ComputeWorldBound(prim).ComputeAlignedRange()
        if not box.IsEmpty() and not all(math.isfinite(c) for c in list(box.GetMin()) + list(box.GetMax())):
            rep.error(f"world bound at {t} is not finite: {box}")


def roundtrip(stage, expected, rep, tol):
    worst = {"joints": 0.0, "markers": 0.0}
    start = stage.GetStartTimeCode()
    if "joints" in expected:
        want = expected["joints"]
        skels = [p for p in stage.Traverse() if p.IsA(UsdSkel.Skeleton)]
        if len(skels) != 1:
            rep.error(f"expected joints but found {len(skels)} Skeleton prims")
        else:
            cache = UsdSkel.Cache()
            query = cache.GetSkelQuery(UsdSkel.Skeleton(skels[0]))
            if not query or not query.GetAnimQuery():
                rep.error("skeleton has no valid animation query")
            else:
                xf = UsdGeom.XformCache()
                for f, frame in enumerate(want):
                    xf.SetTime(Usd.TimeCode(start + f))
                    world = np.asarray(query.ComputeJointWorldTransforms(xf))
                    exp = np.asarray(frame, dtype=np.float64).reshape(-1, 3)
                    if world.shape[0] != exp.shape[0]:
                        rep.error(f"frame {f}: {world.shape[0]} joints, expected {exp.shape[0]}")
                        break
                    err = float(np.max(np.linalg.norm(world[:, 3, :3] - exp, axis=1), initial=0.0))
                    worst["joints"] = max(worst["joints"], err)
                if worst["joints"] > tol:
                    rep.error(f"worst joint position error {worst['joints']:.3g} m > {tol:g} m")
    if "markers" in expected:
        want = expected["markers"]
        pts = [p for p in stage.Traverse() if p.IsA(UsdGeom.Points)]
        if len(pts) != 1:
            rep.error(f"expected markers but found {len(pts)} Points prims")
            return worst
        p = UsdGeom.Points(pts[0])
        labels = pts[0].GetAttribute("mocapseg:markerLabels").Get()
        if len(want) and labels is not None and len(labels) != len(want[0]):
            rep.error(f"{len(labels)} marker labels, expected {len(want[0])}")
        for f, frame in enumerate(want):
            t = Usd.TimeCode(start + f)
            points = np.asarray(p.GetPointsAttr().Get(t) or [], dtype=np.float64).reshape(-1, 3)
            ids = list(p.GetIdsAttr().Get(t) or [])
            exp_ids = [k for k, v in enumerate(frame) if v is not None and all(math.isfinite(c) for c in v)]
            if ids != exp_ids:
                rep.error(f"frame {f}: ids {ids[:10]}... expected {exp_ids[:10]}...")
                return worst
            if ids:
                exp = np.asarray([frame[k] for k in ids], dtype=np.float64)
                err = float(np.max(np.linalg.norm(points - exp, axis=1)))
                worst["markers"] = max(worst["markers"], err)
        if worst["markers"] > tol:
            rep.error(f"worst marker position error {worst['markers']:.3g} m > {tol:g} m")
    return worst


KINDS = ("primitive", "symbol", "segment", "episode")


def covering(ranges, f):
    """The value of the range covering frame f that started last (ties: later in the list), or None."""
    best = None
    for start, end, value in ranges:
        if start <= f < end and (best is None or start >= best[0]):
            best = (start, value)
    return None if best is None else best[1]


def first_difference(a, b, path="$"):
    if type(a) is not type(b) and not (isinstance(a, (int, float)) and isinstance(b, (int, float))):
        return f"{path}: {type(a).__name__} vs {type(b).__name__}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}.{k}: present in only one"
            d = first_difference(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items vs {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{path}: {a!r} vs {b!r}"


def check_steps(rep, who, attrs, frames, ranges, episodes):
    """Reads the four held attributes at the frames that matter; returns how many values were read."""
    times = {0.0, float(max(frames - 1, 0))}
    for start, end, _ in list(ranges) + list(episodes):
        times.update({float(start), float(end - 1), end - 0.5})
    read = 0
    for t in sorted(times):
        f = max(int(math.floor(t)), 0)
        seg = covering(ranges, f)
        want = {
            "primitive": "" if seg is None else seg[0],
            "symbol": -1 if seg is None else seg[1],
            "segment": -1 if seg is None else seg[2],
            "episode": covering(episodes, f),
        }
        if want["episode"] is None:
            want["episode"] = -1
        for kind in KINDS:
            got = attrs[kind].Get(Usd.TimeCode(t))
            read += 1
            if got != want[kind]:
                rep.error(f"{who}: {attrs[kind].GetName()} at {t:g} is {got!r}, expected {want[kind]!r}")
                return read
    return read


def check_annotation(stage, expected, rep):
    """See the module doc; returns the number of attribute values read back."""
    layer = stage.GetRootLayer()
    text = layer.customLayerData.get("mocapseg", {}).get("annotation")
    if not isinstance(text, str):
        rep.error("customLayerData.mocapseg.annotation is missing or not a string")
        return 0
    try:
        got = json.loads(text)
    except ValueError as e:
        rep.error(f"customLayerData.mocapseg.annotation is not JSON: {e}")
        return 0
    want = json.loads(json.dumps(expected))
    if got != want:
        rep.error(f"annotation document differs: {first_difference(got, want)}")
    frames = int(want.get("frames", 0))

    # Group the annotated attributes by body index ("wholeBody" for the sequence).
    groups = {}
    for prim in stage.Traverse():
        for attr in prim.GetAttributes():
            name = attr.GetName()
            body = attr.GetCustomDataByKey("mocapseg:body")
            if not name.startswith("mocapseg:") or body is None:
                continue
            parts = name.split(":")
            index = attr.GetCustomDataByKey("mocapseg:bodyIndex")
            key = "wholeBody" if index is None and parts[1] == "wholeBody" else index
            groups.setdefault(key, []).append((prim, parts, attr, body))

    read = 0
    ids = {}
    bodies = want.get("bodies", [])
    extra = set(groups) - set(range(len(bodies))) - ({"wholeBody"} if want.get("whole_body") else set())
    if extra:
        rep.error(f"annotated attributes for bodies {sorted(map(str, extra))} that the document does not have")
    for b, body in enumerate(bodies):
        who = f"body {b} ({body['name']!r})"
        entries = groups.get(b, [])
        prims = {str(p.GetPath()) for p, _, _, _ in entries}
        names = {parts[1] for _, parts, _, _ in entries}
        if len(prims) != 1 or len(names) != 1:
            rep.error(f"{who}: attributes on {sorted(prims)} under {sorted(names)}, expected one prim and one id")
            continue
        if any(name != body["name"] for _, _, _, name in entries):
            rep.error(f"{who}: customData mocapseg:body does not give the name")
        prim, ident = entries[0][0], names.pop()
        if ident in ids:
            rep.error(f"{who}: id {ident!r} also used by body {ids[ident]}")
        ids[ident] = b
        attrs = {parts[2]: attr for _, parts, attr, _ in entries if len(parts) == 3}
        missing = [k for k in KINDS if k not in attrs]
        if missing:
            rep.error(f"{who}: missing mocapseg:{ident}:{missing}")
            continue
        ranges = [
            (s["start"], s["end"], (s.get("label") or "", -1 if s.get("symbol") is None else s["symbol"], k))
            for k, s in enumerate(body["segments"])
        ]
        episodes = [(e["start"], e["end"], e["id"]) for e in body.get("episodes", [])]
        read += check_steps(rep, who, attrs, frames, ranges, episodes)
        if prim.IsA(UsdGeom.Points):
            if not prim.HasAPI(Usd.CollectionAPI, ident):
                rep.error(f"{who}: {prim.GetPath()} has no CollectionAPI:{ident}")
                continue
            query = Usd.CollectionAPI(prim, ident).ComputeMembershipQuery()
            if not query.IsPathIncluded(prim.GetPath()):
                rep.error(f"{who}: collection {ident} does not include {prim.GetPath()}")
            labels = list(prim.GetAttribute("mocapseg:markerLabels").Get() or [])
            exp_ids = [k for k, label in enumerate(labels) if label in set(body["markers"])]
            got_ids = list(attrs["markerIds"].Get()) if "markerIds" in attrs else None
            read += 1
            if got_ids != exp_ids:
                rep.error(f"{who}: mocapseg:{ident}:markerIds {got_ids}, expected {exp_ids}")
    seq = want.get("whole_body")
    root = stage.GetDefaultPrim()
    if seq:
        attrs = {k: root.GetAttribute(f"mocapseg:wholeBody:{k}") for k in KINDS}
        if not all(a and a.HasAuthoredValue() for a in attrs.values()):
            rep.error(f"whole body: {root.GetPath()} lacks some of mocapseg:wholeBody:{list(KINDS)}")
        else:
            labels = seq.get("labels", {})
            ranges = [
                (s, e, (labels.get(str(sym), ""), sym, k))
                for k, ((s, e), sym) in enumerate(zip(seq["intervals"], seq["symbols"]))
            ]
            episodes = [(e["start"], e["end"], e["id"]) for e in seq.get("episodes", [])]
            read += check_steps(rep, "whole body", attrs, frames, ranges, episodes)
        activity = root.GetAttribute("mocapseg:wholeBody:activity")
        spans = [(a["start"], a["end"], a["id"]) for a in seq.get("activities", [])]
        if spans and not (activity and activity.HasAuthoredValue()):
            rep.error(f"whole body: {root.GetPath()} lacks mocapseg:wholeBody:activity")
        elif not spans and activity and activity.HasAuthoredValue():
            rep.error("whole body: mocapseg:wholeBody:activity without activities in the document")
        elif spans:
            times = {0.0, float(max(frames - 1, 0))}
            for start, end, _ in spans:
                times.update({float(start), float(end - 1), end - 0.5})
            for t in sorted(times):
                want_id = covering(spans, max(int(math.floor(t)), 0))
                want_id = -1 if want_id is None else want_id
                got = activity.Get(Usd.TimeCode(t))
                read += 1
                if got != want_id:
                    rep.error(f"whole body: mocapseg:wholeBody:activity at {t:g} is {got!r}, expected {want_id}")
                    break
    elif "wholeBody" in groups:
        rep.error("mocapseg:wholeBody attributes without a whole-body sequence in the document")
    return read


def check_file(path, expect, tol, validators, annotation=None):
    rep = Report(path)
    info = {"samples": 0, "worst": None, "annotation": None}
    with Tf.DiagnosticTrap() as trap:
        try:
            stage = Usd.Stage.Open(path)
        except Tf.ErrorException as e:
            rep.error(f"cannot open: {e}")
            stage = None
        if stage is not None:
            check_metadata(stage, rep)
            ctx = UsdValidation.ValidationContext(validators)
            for e in ctx.Validate(stage):
                kind = e.GetType()
                sites = ", ".join(str(s.GetPrim().GetPath()) if s.GetPrim() else str(s.GetLayer()) for s in e.GetSites())
                msg = f"[{e.GetName()}] {e.GetMessage()} ({sites})"
                if kind == UsdValidation.ValidationErrorType.Error:
                    rep.error(msg)
                elif kind == UsdValidation.ValidationErrorType.Warn:
                    rep.warn(msg)
                else:
                    print(f"{path}: info: {msg}")
            for prim in stage.Traverse():
                if prim.IsA(UsdSkel.Skeleton):
                    check_skeleton(prim, rep)
                elif prim.IsA(UsdSkel.Animation):
                    info["samples"] += check_animation(prim, rep)
                elif prim.IsA(UsdGeom.Points):
                    check_points(prim, rep)
            check_bounds(stage, rep)
            if expect is not None:
                if isinstance(expect, dict):  # already loaded (scripts/check_roundtrip.py: numpy arrays)
                    expected = expect
                else:
                    with open(expect) as fh:
                        expected = json.load(fh)
                info["worst"] = roundtrip(stage, expected, rep, tol)
            if annotation is not None:
                with open(annotation) as fh:
                    info["annotation"] = check_annotation(stage, json.load(fh), rep)
        for d in trap.GetErrors():
            rep.error(f"Tf: {d.commentary}")
        for d in trap.GetWarnings():
            rep.warn(f"Tf: {d.commentary}")
        trap.Clear()
    return rep, info


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("files", nargs="+")
    ap.add_argument("--expect-json", action="append", default=[], help="expected positions, one per file in order")
    ap.add_argument("--tolerance", type=float, default=1e-5, help="round-trip tolerance in metres")
    ap.add_argument(
        "--expect-annotation", action="append", default=[], help="expected annotation JSON, one per file in order"
    )
    args = ap.parse_intermixed_args()
    if args.expect_json and len(args.expect_json) != len(args.files):
        ap.error(f"{len(args.expect_json)} --expect-json for {len(args.files)} files")
    if args.expect_annotation and len(args.expect_annotation) != len(args.files):
        ap.error(f"{len(args.expect_annotation)} --expect-annotation for {len(args.files)} files")

    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    errors = warnings = 0
    worst_j = worst_m = 0.0
    compared = False
    annotated = None
    for i, path in enumerate(args.files):
        expect = args.expect_json[i] if args.expect_json else None
        annotation = args.expect_annotation[i] if args.expect_annotation else None
        rep, info = check_file(path, expect, args.tolerance, validators, annotation)
        if info["annotation"] is not None:
            annotated = (annotated or 0) + info["annotation"]
        errors += rep.errors
        warnings += rep.warnings
        if info["worst"] is not None:
            compared = True
            worst_j = max(worst_j, info["worst"]["joints"])
            worst_m = max(worst_m, info["worst"]["markers"])
    summary = f"{len(args.files)} files, {errors} errors, {warnings} warnings ({len(validators)} validators)"
    if compared:
        summary += f"; round trip worst joint error {worst_j:.3g} m, worst marker error {worst_m:.3g} m"
    if annotated is not None:
        summary += f"; annotation read back: {annotated} values"
    print(summary)
    return 1 if errors or warnings else 0


if __name__ == "__main__":
    sys.exit(main())
