#!/usr/bin/env python3
"""How well `mocapseg convert --fill-gaps` fills marker gaps, against the truth and three peers in the same run.

Usage: .venv/bin/python scripts/measure_fill.py [--bin PATH] [--data DIR] [--gaps N] [--seed S] [--json FILE]

Truth from real takes: in every C3D file of DIR (default ../shared/data/c3d), for each gap length of 0.1, 0.25,
0.5 and 1.0 s, up to N (default 8) gaps are blanked at seeded random places in seeded random markers, each
inside a complete stretch of its marker (seen from 2 frames before to 2 frames after), the gaps of one file and
length far enough apart in time that none sees another's. The blanked file is written with ezc3d and filled:

  - mocapseg: `convert BLANKED -o FILLED.c3d --fill-gaps --max-gap L+1 frame`, read back with ezc3d (its
    residual-0 samples must be exactly the blanked ones), and the same to .glb for the annotation's method per
    stretch (rigid / curve);
  - SciPy `CubicSpline` per coordinate over the marker's measured frames (what a Python user writes);
  - kineticstoolkit 0.17 `TimeSeries.fill_missing_samples(method="pchip")`, if importable;
  - rigid donors: the three markers seen through the gap whose distance to the gapped one varies least over
    the take, Kabsch from the frame before the gap and from the frame after, blended linearly (Vicon's
    rigid-body fill with donors a person would pick).

Markers are the C3D points less model outputs (POINT:ANGLES, FORCES, MOMENTS, POWERS, SCALARS, REACTIONS
and labels ending so) and points seen in under half the frames. Errors are Euclidean, metres, per filled
sample: RMS and worst per gap length and method, on all gaps each method filled and on the gaps every
method filled ("common"). Files mocapseg's thresholds were chosen on (TUNED) are reported apart from the
others. Prints a table; --json writes every figure.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import ezc3d
from scipy.interpolate import CubicSpline
from pygltflib import GLTF2

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
LENGTHS = [0.1, 0.25, 0.5, 1.0]
# The files fill.rs's constants (DONOR_SD, MAX_DONORS, the donor weights) were chosen on.
TUNED = {"c3dorg-s03_gait-pig.c3d", "cmu_85_02.c3d"}
OUTPUT_GROUPS = ["ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"]
OUTPUT_SUFFIXES = ("angles", "force", "moment", "power")

try:
    import kineticstoolkit as ktk  # noqa: E402
except Exception as e:  # not installed: the peer is reported as missing
    ktk = None
    KTK_WHY = str(e).splitlines()[0] if str(e) else type(e).__name__
else:
    KTK_WHY = None


def units_to_metres(c):
    try:
        u = c["parameters"]["POINT"]["UNITS"]["value"][0].strip().lower()
    except (KeyError, IndexError):
        u = "mm"
    return {"mm": 0.001, "cm": 0.01, "m": 1.0, "in": 0.0254}.get(u, 0.001)


def marker_indices(c, pts):
    labels = [s.strip() for s in c["parameters"]["POINT"]["LABELS"]["value"]]
    if "LABELS2" in c["parameters"]["POINT"]:
        labels += [s.strip() for s in c["parameters"]["POINT"]["LABELS2"]["value"]]
    labels = labels[: pts.shape[1]]
    outputs = set()
    for g in OUTPUT_GROUPS:
        if g in c["parameters"]["POINT"]:
            outputs.update(s.strip() for s in c["parameters"]["POINT"][g]["value"])
    frames = pts.shape[2]
    out = []
    for i, lab in enumerate(labels):
        base = lab.split(":")[-1].lower()
        if lab in outputs or base.endswith(OUTPUT_SUFFIXES):
            continue
        seen = np.isfinite(pts[:3, i, :]).all(axis=0)
        if seen.sum() >= frames / 2:
            out.append(i)
    return labels, out


def choose_gaps(rng, valid, markers, n_frames, length, count):
    """Up to `count` (marker, start) pairs, each inside a complete stretch, far apart in time."""
    gaps, taken = [], []
    for _ in range(count * 40):
        if len(gaps) >= count:
            break
        m = markers[rng.integers(len(markers))]
        if n_frames < length + 6:
            break
        a = int(rng.integers(2, n_frames - length - 2))
        b = a + length
        if not valid[m, a - 2 : b + 2].all():
            continue
        pad = max(length, 10)
        if any(a < tb + pad and ta < b + pad for ta, tb in taken):
            continue
        taken.append((a, b))
        gaps.append((m, a))
    return gaps


def fit_labels(c):
    """ezc3d writes only files whose LABELS have exactly USED entries (several c3d.org samples carry more
    or fewer): cut or pad them so it can write the blanked copy; mocapseg reads labels by index."""
    for group, n in (("POINT", c["data"]["points"].shape[1]), ("ANALOG", c["data"]["analogs"].shape[1])):
        g = c["parameters"].get(group, {})
        if "LABELS" in g:
            labels = list(g["LABELS"]["value"])
            if len(labels) != n:
                labels = (labels + [f"{group[0]}{i + 1}" for i in range(len(labels), n)])[:n]
                c.add_parameter(group, "LABELS", labels)
        for extra in ("DESCRIPTIONS", "UNITS") if group == "ANALOG" else ("DESCRIPTIONS",):
            if extra in g and len(g[extra]["value"]) not in (n, 1):
                vals = list(g[extra]["value"])
                c.add_parameter(group, extra, (vals + [""] * n)[:n])


def kabsch(P, Q):
    """R, t with R @ p + t ~ q for the rows of P, Q."""
    cp, cq = P.mean(0), Q.mean(0)
    H = (P - cp).T @ (Q - cq)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, 1.0, d]) @ U.T
    return R, cq - R @ cp


def fill_spline(X, valid, m, a, b):
    t = np.flatnonzero(valid[m])
    cs = CubicSpline(t, X[m, t, :], axis=0)
    return cs(np.arange(a, b))


def fill_ktk(X, valid, m, a, b, rate):
    ts = ktk.TimeSeries(time=np.arange(X.shape[1]) / rate)
    data = np.full((X.shape[1], 4), np.nan)
    data[:, :3] = np.where(valid[m][:, None], X[m], np.nan)
    data[:, 3] = 1.0
    ts = ts.add_data("m", data)
    filled = ts.fill_missing_samples(b - a, method="pchip")
    return filled.data["m"][a:b, :3]


def fill_donors(X, valid, markers, m, a, b):
    """The rigid-donor peer; None when fewer than 3 markers are seen through the gap."""
    cands = []
    for d in markers:
        if d == m or not valid[d, a - 1 : b + 1].all():
            continue
        both = valid[m] & valid[d]
        if both.sum() < 10:
            continue
        dist = np.linalg.norm(X[m, both] - X[d, both], axis=1)
        cands.append((dist.std(), d))
    if len(cands) < 3:
        return None
    donors = [d for _, d in sorted(cands)[:3]]
    fl, fr = a - 1, b
    out = []
    for f in range(a, b):
        Q = X[donors, f]
        Rl, tl = kabsch(X[donors, fl], Q)
        Rr, tr = kabsch(X[donors, fr], Q)
        xl = Rl @ X[m, fl] + tl
        xr = Rr @ X[m, fr] + tr
        w = (f - fl) / (fr - fl)
        out.append((1 - w) * xl + w * xr)
    return np.array(out)


def glb_fills(path):
    """{(marker label, start): method} from a glTF's annotation."""
    g = GLTF2().load(path)
    docs = []
    for a in g.animations or []:
        if isinstance(a.extras, dict) and "mocapseg" in a.extras:
            docs.append(a.extras["mocapseg"])
    for s in g.scenes or []:
        if isinstance(s.extras, dict) and "annotation" in s.extras.get("mocapseg", {}):
            docs.append(s.extras["mocapseg"]["annotation"])
    out = {}
    for d in docs:
        for fm in d.get("filled", []):
            for st in fm["stretches"]:
                out[(fm["marker"], st["start"])] = st["method"]
    return out


def measure_file(path, args, bin_path, tmp):
    name = os.path.basename(path)
    try:
        c = ezc3d.c3d(path)
    except Exception as e:  # a file ezc3d cannot read
        return None, f"ezc3d cannot read it: {str(e).splitlines()[0] if str(e) else e}"
    pts = np.array(c["data"]["points"], dtype=float)
    if pts.shape[1] == 0 or pts.shape[2] < 20:
        return None, "no markers or too few frames"
    rate = float(c["header"]["points"]["frame_rate"])
    scale = units_to_metres(c)
    labels, markers = marker_indices(c, pts)
    if not markers:
        return None, "no marker seen in half its frames"
    X = np.transpose(pts[:3], (1, 2, 0)) * scale  # [marker][frame][xyz], metres
    # a sample at exactly (0, 0, 0) is a gap some writers leave valid: no truth there
    X[(X == 0).all(axis=2)] = np.nan
    valid = np.isfinite(X).all(axis=2)
    n_frames = X.shape[1]
    rows = []
    for li, L in enumerate(LENGTHS):
        length = max(1, int(round(L * rate)))
        rng = np.random.default_rng([args.seed, li, sum(name.encode())])
        gaps = choose_gaps(rng, valid, markers, n_frames, length, args.gaps)
        if not gaps:
            continue
        blanked = ezc3d.c3d(path)
        bp = blanked["data"]["points"]
        res = blanked["data"]["meta_points"]["residuals"]
        for m, a in gaps:
            bp[:, m, a : a + length] = np.nan
            bp[3, m, a : a + length] = 1.0
            res[0, m, a : a + length] = -1.0
        blanked["data"]["points"] = bp
        blanked["data"]["meta_points"]["residuals"] = res
        src = os.path.join(tmp, f"{name[:-4]}-{li}.c3d")
        fit_labels(blanked)
        try:
            blanked.write(src)
        except Exception as e:  # ezc3d refuses to write some files it reads
            return None, f"ezc3d cannot write it back: {str(e).splitlines()[0][:100]}"
        Xb = X.copy()
        vb = valid.copy()
        for m, a in gaps:
            Xb[m, a : a + length] = np.nan
            vb[m, a : a + length] = False
        out_c3d = os.path.join(tmp, f"{name[:-4]}-{li}-filled.c3d")
        out_glb = os.path.join(tmp, f"{name[:-4]}-{li}-filled.glb")
        max_gap = f"{(length + 0.5) / rate:.6f}"
        for out in (out_c3d, out_glb):
            r = subprocess.run([bin_path, "convert", src, "-o", out, "--fill-gaps", "--max-gap", max_gap],
                               capture_output=True, text=True)
            if r.returncode != 0:
                return None, f"mocapseg failed: {r.stderr.strip().splitlines()[-1]}"
        f = ezc3d.c3d(out_c3d)
        fp = np.transpose(np.array(f["data"]["points"], dtype=float)[:3], (1, 2, 0)) * scale
        fres = np.array(f["data"]["meta_points"]["residuals"], dtype=float)[0]
        methods = glb_fills(out_glb)
        blank_mask = np.zeros_like(valid)
        for m, a in gaps:
            blank_mask[m, a : a + length] = True
        # every blanked sample that came back filled must be flagged residual 0
        wrong_flags = int((blank_mask & np.isfinite(fp).all(axis=2) & (fres != 0)).sum())
        for m, a in gaps:
            b = a + length
            truth = X[m, a:b]
            row = {"file": name, "length_s": L, "frames": length, "marker": labels[m], "start": a,
                   "tuned": name in TUNED, "errors": {}, "wrong_flags": wrong_flags}
            got = fp[m, a:b]
            if np.isfinite(got).all():
                row["mocapseg_method"] = methods.get((labels[m], a), "?")
                row["errors"]["mocapseg"] = np.linalg.norm(got - truth, axis=1).tolist()
            else:
                row["mocapseg_method"] = "unfilled"
            try:
                row["errors"]["spline"] = np.linalg.norm(fill_spline(Xb, vb, m, a, b) - truth, axis=1).tolist()
            except Exception:
                pass
            if ktk is not None:
                try:
                    g = fill_ktk(Xb, vb, m, a, b, rate)
                    if np.isfinite(g).all():
                        row["errors"]["ktk_pchip"] = np.linalg.norm(g - truth, axis=1).tolist()
                except Exception as e:
                    row["ktk_error"] = str(e)[:120]
            g = fill_donors(Xb, vb, markers, m, a, b)
            if g is not None:
                row["errors"]["rigid_donors"] = np.linalg.norm(g - truth, axis=1).tolist()
            rows.append(row)
    return rows, None


def stats(errs):
    if not errs:
        return None
    e = np.concatenate([np.asarray(x) for x in errs])
    return {"rms": float(np.sqrt(np.mean(e**2))), "worst": float(e.max()), "samples": int(e.size),
            "gaps": len(errs)}


def summarise(rows, methods):
    out = {}
    for L in LENGTHS:
        rs = [r for r in rows if r["length_s"] == L]
        if not rs:
            continue
        entry = {"gaps": len(rs)}
        for m in methods:
            entry[m] = stats([r["errors"][m] for r in rs if m in r["errors"]])
        common = [r for r in rs if all(m in r["errors"] for m in methods)]
        entry["common_gaps"] = len(common)
        entry["common"] = {m: stats([r["errors"][m] for r in common]) for m in methods}
        for how in ("rigid", "curve"):
            sub = [r for r in rs if r.get("mocapseg_method") == how]
            entry[f"mocapseg_{how}"] = stats([r["errors"]["mocapseg"] for r in sub])
            entry[f"{how}_gaps_peers"] = {m: stats([r["errors"][m] for r in sub if m in r["errors"]])
                                          for m in methods if m != "mocapseg"}
        entry["unfilled"] = sum(1 for r in rs if r.get("mocapseg_method") == "unfilled")
        out[str(L)] = entry
    return out


def fmt(s):
    return "      -       " if s is None else f"{s['rms'] * 1000:6.1f} {s['worst'] * 1000:6.1f} ({s['gaps']:3d})"


def print_table(title, summary, methods):
    print(f"\n{title}: RMS and worst error, mm (gaps)")
    print(f"{'gap s':>6} {'n':>4}  " + "  ".join(f"{m:>20}" for m in methods) + f"  {'mocapseg rigid':>20}"
          f"  {'mocapseg curve':>20}  unfilled")
    for L, e in summary.items():
        print(f"{L:>6} {e['gaps']:>4}  " + "  ".join(f"{fmt(e[m]):>20}" for m in methods)
              + f"  {fmt(e['mocapseg_rigid']):>20}  {fmt(e['mocapseg_curve']):>20}  {e['unfilled']}")
    print("  same gaps, every method filled:")
    for L, e in summary.items():
        print(f"{L:>6} {e['common_gaps']:>4}  " + "  ".join(f"{fmt(e['common'][m]):>20}" for m in methods))
    print("  the gaps mocapseg filled rigidly, peers on them:")
    for L, e in summary.items():
        print(f"{L:>6}       " + "  ".join(f"{fmt(e['rigid_gaps_peers'].get(m)):>20}" for m in methods
                                         if m != "mocapseg") + f"  mocapseg {fmt(e['mocapseg_rigid'])}")


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--bin", default=os.path.join(ROOT, "target", "release", "mocapseg"))
    p.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data", "c3d"))
    p.add_argument("--gaps", type=int, default=8)
    p.add_argument("--seed", type=int, default=24)
    p.add_argument("--json")
    args = p.parse_args()
    if not os.path.exists(args.bin):
        print(f"measure_fill: no binary at {args.bin} (cargo build --release)", file=sys.stderr)
        return 2
    files = sorted(os.path.join(args.data, f) for f in os.listdir(args.data) if f.lower().endswith(".c3d"))
    methods = ["mocapseg", "spline"] + (["ktk_pchip"] if ktk is not None else []) + ["rigid_donors"]
    if ktk is None:
        print(f"kineticstoolkit not importable ({KTK_WHY}): its peer is left out", file=sys.stderr)
    rows, skipped = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for path in files:
            r, why = measure_file(path, args, args.bin, tmp)
            if r is None:
                skipped.append((os.path.basename(path), why))
                print(f"skipped {os.path.basename(path)}: {why}", file=sys.stderr)
                continue
            rows.extend(r)
    wrong = sum(r["wrong_flags"] for r in {(r["file"], r["length_s"]): r for r in rows}.values())
    result = {
        "seed": args.seed,
        "files": sorted({r["file"] for r in rows}),
        "skipped": skipped,
        "tuned_on": sorted(TUNED),
        "all": summarise(rows, methods),
        "held_out": summarise([r for r in rows if not r["tuned"]], methods),
        "tuned": summarise([r for r in rows if r["tuned"]], methods),
        "filled_samples_not_flagged": wrong,
        "rigid_samples_over_5cm": int(sum(np.sum(np.asarray(r["errors"]["mocapseg"]) > 0.05) for r in rows
                                          if r.get("mocapseg_method") == "rigid")),
    }
    print(f"{len(result['files'])} files, {len(rows)} gaps (seed {args.seed}); skipped: "
          + ", ".join(f"{n} ({w})" for n, w in skipped))
    print_table("all files", result["all"], methods)
    print_table(f"held out (not {', '.join(sorted(TUNED))})", result["held_out"], methods)
    print(f"\nfilled samples not flagged residual 0: {wrong}; rigid-filled samples > 5 cm from the truth: "
          f"{result['rigid_samples_over_5cm']}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump({**result, "gaps": rows}, fh)
    return 0


if __name__ == "__main__":
    sys.exit(main())
