#!/usr/bin/env python3
"""Compare mocapseg's C3D reader (and writer) against ezc3d and py-c3d (the `c3d` package).

Usage: .venv/bin/python scripts/compare_c3d.py [--no-write] FILE...   (default: ../shared/data/c3d/*.c3d)

For every file:
  1. our reading (examples/c3d_dump: positions in the file's units and axes, validity, residuals, labels,
     rate, frames, first frame, analog, events) against ezc3d and against py-c3d, each where it can read
     the file (ezc3d cannot read MIPS files; a file both refuse is reported as unverified);
  2. unless --no-write, the file converted by our writer (examples/c3d_convert) read by ezc3d and py-c3d,
     against our reading of the original: the same numbers, gaps, labels, analog.
Prints a line per file with the worst differences and a summary line; exits 1 on any mismatch beyond
storage precision (or if an oracle cannot read a file we wrote).
"""
import atexit
import glob
import json
import os
import subprocess
import sys
import shutil
import tempfile
import warnings

import numpy as np

warnings.simplefilter("ignore")
import c3d as pyc3d  # noqa: E402
import ezc3d  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
EXAMPLES = os.path.join(ROOT, "target", "release", "examples")

# Positions: relative 2e-6 (float32 rounding twice: metres in the Take, back to source units) plus an
# absolute floor; int files add nothing (raw × scale on both sides).
POS_REL, POS_ABS = 2e-6, 1e-6
ANALOG_REL = 2e-6


def build():
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "c3d_dump", "--example",
                    "c3d_convert"], cwd=ROOT, check=True)


def ours(path):
    out = subprocess.run([os.path.join(EXAMPLES, "c3d_dump"), path], capture_output=True, text=True)
    if out.returncode != 0:
        raise RuntimeError(out.stderr.strip())
    d = json.loads(out.stdout)
    n, f = d["points"], d["frames"]
    pos = np.array([np.nan if v is None else v for v in d["positions"]], dtype=np.float64).reshape(f, n, 3) \
        if n and f else np.zeros((f, n, 3))
    d["pos"] = pos
    d["valid_arr"] = np.array(d["valid"], dtype=bool).reshape(f, n) if n and f else np.zeros((f, n), bool)
    d["res_arr"] = np.array([np.nan if v is None else v for v in d["residuals"]]).reshape(f, n) \
        if n and f else np.zeros((f, n))
    if d["analog"]:
        c = d["analog"]["channels"]
        d["analog_arr"] = np.array([np.nan if v is None else v for v in d["analog"]["data"]]).reshape(-1, c)
    else:
        d["analog_arr"] = np.zeros((0, 0))
    return d


def read_ezc3d(path, lenient=False):
    try:
        e = ezc3d.c3d(path, ignore_bad_formatting=lenient)
    except Exception as ex:  # noqa: BLE001
        return None, str(ex).splitlines()[0][:80]
    p = e["data"]["points"]  # (4, n, f)
    r = e["data"]["meta_points"]["residuals"]  # (1, n, f)
    a = e["data"]["analogs"]  # (1, c, samples)
    labels = []
    params = e["parameters"]["POINT"]
    for k in ["LABELS"] + [f"LABELS{i}" for i in range(2, 20)]:
        if k in params:
            labels += [s.strip() for s in params[k]["value"]]
    pos = np.transpose(p[:3], (2, 1, 0)).astype(np.float64)
    events = []
    ev = e["parameters"].get("EVENT", {})
    if "TIMES" in ev and "USED" in ev:
        used = int(np.asarray(ev["USED"]["value"]).ravel()[0])
        times = np.asarray(ev["TIMES"]["value"], dtype=np.float64)  # (2, n): minutes, seconds
        ev_labels = [s.strip() for s in ev.get("LABELS", {}).get("value", [])]
        for i in range(min(used, times.shape[1] if times.ndim == 2 else 0)):
            events.append((ev_labels[i] if i < len(ev_labels) else "", 60 * times[0, i] + times[1, i]))
    return {
        "events": events,
        "pos": pos,
        # ezc3d leaves NaN coordinates stored with a non-negative residual as they are; we (and py-c3d) make
        # them gaps.
        "valid": (r[0].T >= 0) & np.isfinite(pos).all(axis=2),
        "labels": labels[: p.shape[1]],
        "rate": float(e["header"]["points"]["frame_rate"]),
        "frames": p.shape[2],
        "analog": a[0].T.astype(np.float64),
    }, None


def read_pyc3d(path):
    try:
        with open(path, "rb") as h:
            r = pyc3d.Reader(h)
            pts, ana = [], []
            for _, p, a in r.read_frames(copy=True):
                pts.append(p)
                if np.size(a):
                    ana.append(np.asarray(a, dtype=np.float64).T)
            n = r.point_used
            labels = [s.strip() for s in r.point_labels][:n] if n else []
            first = r.first_frame
            rate = float(r.point_rate)
            hdr_times = list(r.header.event_timings)
            hdr_labels = [s.strip() for s in r.header.event_labels]
    except Exception as ex:  # noqa: BLE001
        return None, repr(ex)[:80]
    pts = np.array(pts, dtype=np.float64).reshape(len(pts), n, 5) if pts else np.zeros((0, n, 5))
    return {
        "pos": pts[:, :, :3],
        "valid": pts[:, :, 3] >= 0,
        "residual": pts[:, :, 3],
        "labels": labels,
        "rate": rate,
        "frames": pts.shape[0],
        "first_frame": first,
        "analog": np.concatenate(ana, axis=0) if ana else np.zeros((0, 0)),
        "header_events": list(zip(hdr_labels, hdr_times)),
    }, None


def compare(mine, other, name, check_residual=False, check_first=True):
    """Returns (problems, figures) comparing our dump with an oracle's reading."""
    problems, figs = [], {}
    if other["frames"] == 0 and not mine["points"] and mine["analog_arr"].size == 0:
        # No points and no analog: the frame count lives only in the header and parameters.
        return problems, {"frames": "header-only"}
    if other["frames"] != mine["frames"]:
        problems.append(f"frames {other['frames']} vs ours {mine['frames']}")
        return problems, figs
    if abs(other["rate"] - mine["rate"]) > 1e-6 * max(1.0, mine["rate"]):
        problems.append(f"rate {other['rate']} vs ours {mine['rate']}")
    if "first_frame" in other and check_first and other["first_frame"] != mine["first_frame"]:
        problems.append(f"first frame {other['first_frame']} vs ours {mine['first_frame']}")
    if mine["points"] and other["labels"] != mine["labels"]:
        bad = [(a, b) for a, b in zip(other["labels"], mine["labels"]) if a != b][:2]
        problems.append(f"labels differ ({len(other['labels'])} vs {len(mine['labels'])}; {bad})")
    for key, origin in (("events", "parameters"), ("header_events", "header")):
        if key in other:
            ours_e = [(e["label"], e["time"]) for e in mine["events"] if e["origin"] == origin]
            theirs = [(str(a), float(b)) for a, b in other[key]]
            if len(ours_e) != len(theirs) or any(
                    a[0] != b[0] or abs(a[1] - b[1]) > 1e-5 for a, b in zip(ours_e, theirs)):
                problems.append(f"{origin} events {theirs[:2]}... vs ours {ours_e[:2]}...")
            figs[f"{origin[:3]}_events"] = len(ours_e)
    mv, ov = mine["valid_arr"], other["valid"]
    if mv.shape != ov.shape:
        problems.append(f"point shape {ov.shape} vs ours {mv.shape}")
        return problems, figs
    gaps = int((mv != ov).sum())
    figs["gap_diff"] = gaps
    if gaps:
        problems.append(f"{gaps} samples differ in validity")
    both = mv & ov
    if both.any():
        a, b = mine["pos"][both], other["pos"][both]
        d = np.abs(a - b)
        tol = POS_REL * np.abs(b) + POS_ABS
        figs["pos"] = float(d.max())
        if (d > tol).any():
            problems.append(f"positions differ by up to {d.max():.3g} (tolerance {tol.max():.3g})")
    else:
        figs["pos"] = 0.0
    if check_residual and "residual" in other and both.any():
        d = np.abs(mine["res_arr"][both] - other["residual"][both])
        figs["res"] = float(d.max())
        if d.max() > 1e-4 * max(1.0, float(np.abs(other["residual"][both]).max())):
            problems.append(f"residuals differ by up to {d.max():.3g}")
    ma, oa = mine["analog_arr"], other["analog"]
    if ma.size or oa.size:
        if ma.shape != oa.shape:
            problems.append(f"analog shape {oa.shape} vs ours {ma.shape}")
        else:
            d = np.abs(ma - oa)
            scale = np.maximum(np.abs(oa).max(axis=0, keepdims=True), 1e-12)
            figs["analog"] = float((d / scale).max()) if d.size else 0.0
            if (d > ANALOG_REL * scale + 1e-9).any():
                problems.append(f"analog differs by up to {d.max():.3g} (relative {figs['analog']:.3g})")
    return problems, figs


def fmt(figs):
    return " ".join(f"{k}={v:.2g}" if isinstance(v, float) else f"{k}={v}" for k, v in figs.items())


def verdict(oracle, note, mine, theirs, name, worst, **options):
    """One oracle's reading of a file against ours: the report line's part and whether they differ; `worst`
    takes the largest differences."""
    p, f = compare(mine, theirs, name, **options)
    for k in worst:
        worst[k] = max(worst[k], f.get(k, 0.0))
    text = f"{oracle} ok" if not p else f"{oracle} MISMATCH"
    return text + note + " " + fmt(f) + ("" if not p else " " + "; ".join(p)), bool(p)


def main(argv):
    write = "--no-write" not in argv
    files = [a for a in argv if not a.startswith("--")]
    if not files:
        files = sorted(glob.glob(os.path.join(ROOT, "..", "shared", "data", "c3d", "*.c3d")))
    build()
    n_fail = n_unverified = 0
    matched = {"ezc3d": 0, "py-c3d": 0}
    n_written_ok = 0
    worst = {"pos": 0.0, "analog": 0.0}
    tmp = tempfile.mkdtemp(prefix="compare_c3d_")
    atexit.register(shutil.rmtree, tmp, ignore_errors=True)
    for path in files:
        name = os.path.basename(path)
        try:
            mine = ours(path)
        except Exception as ex:  # noqa: BLE001
            print(f"FAIL {name}: our reader: {ex}")
            n_fail += 1
            continue
        line, bad = [], False
        verified = False
        ez, ez_err = read_ezc3d(path)
        no_params = any("holds no parameters" in w for w in mine["warnings"])
        if ez is not None and no_params and ez["frames"] == 0:
            ez, ez_err = None, "reads no points from a file without parameters"
        # (ezc3d's ignore_bad_formatting is no oracle: on s22 it stops at a long description and reads
        # garbage; on s18 it crashes.)
        py, py_err = read_pyc3d(path)
        patched = ""
        if py is None and "inconsistent scale factor" in py_err and mine["processor"] in ("intel", "mips"):
            # py-c3d refuses a header scale that disagrees with POINT:SCALE (we warn and use the parameter):
            # give it a copy with the header scale set to the parameter's.
            import struct
            data = bytearray(open(path, "rb").read())
            data[12:16] = struct.pack(">f" if mine["processor"] == "mips" else "<f", mine["scale"])
            fixed = os.path.join(tmp, "hdrfix_" + name)
            open(fixed, "wb").write(data)
            py, py_err = read_pyc3d(fixed)
            patched = " (header scale patched to POINT:SCALE)"
        for oracle, note, theirs, err, options in (("ezc3d", "", ez, ez_err, {}),
                                                   ("py-c3d", patched, py, py_err, {"check_residual": True})):
            if theirs is None:
                line.append(f"{oracle} cannot read ({err})")
                continue
            text, differs = verdict(oracle, note, mine, theirs, name, worst, **options)
            line.append(text)
            bad |= differs
            matched[oracle] += not differs
            verified = True
        if not verified:
            n_unverified += 1
        if write:
            out = os.path.join(tmp, name)
            r = subprocess.run([os.path.join(EXAMPLES, "c3d_convert"), path, out], capture_output=True, text=True)
            if r.returncode != 0:
                line.append(f"WRITE FAILED {r.stderr.strip()[:100]}")
                bad = True
            else:
                wrote = []
                for label, reader in (("ezc3d", read_ezc3d), ("py-c3d", read_pyc3d)):
                    o, err = reader(out)
                    if o is None:
                        wrote.append(f"{label} cannot read ours ({err})")
                        bad = True
                        continue
                    p, f = compare(mine, o, name, check_residual=True)
                    wrote.append(f"{label} " + ("ok" if not p else "MISMATCH " + "; ".join(p)))
                    bad |= bool(p)
                n_written_ok += all(w.endswith("ok") for w in wrote)
                line.append("written: " + ", ".join(wrote))
        n_fail += bad
        print(f"{'FAIL' if bad else 'ok  '} {name}: " + " | ".join(line))
    print(f"summary: {len(files)} files, {matched['ezc3d']} matched ezc3d, {matched['py-c3d']} matched py-c3d, {n_unverified} unverified "
          f"(no oracle reads them), {n_fail} failed; written files read back equal by both: {n_written_ok}"
          f"{'' if write else ' (not checked)'}; worst position diff {worst['pos']:.3g} (source units), worst "
          f"analog relative diff {worst['analog']:.3g}")
    return 1 if n_fail else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
