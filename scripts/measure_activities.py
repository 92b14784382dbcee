#!/usr/bin/env python3
"""Activities measured against people and against known cuts (called by measure_understanding.py, or alone).

A. Behaviour changes: on the two CMU exercise takes that Fox et al. (AOAS 2014) annotated and that are in
   ../shared/data/bvh (cmu_14_14_exercise, cmu_14_20_exercise), the boundaries of `segment --episodes`'s
   whole-body activities against the label changes of ../shared/data/labels/mocap6_cmu/truelabels_*.txt:
   precision, recall and F within +-1 s and +-0.5 s, each true boundary matched at most once (greedy by
   distance). Label window t (1-based) covers BVH frames 12(t-1)..12t-1, so a change between windows t and
   t+1 is a boundary at frame 12t. Beside it, the baselines a user would pick, on the same take's joint
   angles (every BVH rotation channel, unwrapped, one sample per label window = 10 fps, z-scored):
   - ruptures Pelt(model="rbf") with its default min_size and jump, penalty ln(n);
   - ruptures KernelCPD(kernel="rbf") told the true number of boundaries;
   - evenly spaced cuts, as many as the true boundaries.
   mocapseg's activity parameters: the partition penalty was chosen on cmu_14_14 ("tuned on"), the known
   cuts of part B and the chains of seven styles (part C); cmu_14_20 ("checked") was not used to choose. The "both" rows pool the matches of the two takes (as the issue's 0.83 for Pelt).
B. Known cuts: real clips of different actions on one skeleton concatenated A B A B (the takes of
   measure_understanding.py's part 2, plus two CMU subject-14 clips: 14_14's jumping jacks and 14_20's
   up-and-down): activity boundaries within +-0.25 s of the true cuts, and whether the repeats of a clip are
   covered by the same activity ids (the ids of the activities that overlap the clip by more than the
   tolerance, in order).

C. Content chains (held-out styles): for each of the 15 styles of ../shared/data/library/bandai1 (CC BY-NC:
   read here, never shipped), five takes of five different contents in that style (chosen by a seeded
   random draw per style), end to end, the hips' ground path shifted to start where the last take ended;
   the true boundaries are the junctions. Activity boundaries within +-1 s and +-0.5 s, beside Pelt as in
   part A on the same chain. The activity penalty was chosen on the chains of the first seven styles in
   alphabetical order (with 14_14 and the known cuts); the other eight are reported apart ("held out").

Everything runs `segment --episodes` with the CLI's defaults (bodies that the default bound cannot fit are
left out by measure_understanding.feasible_bodies, with a note). Usage:
.venv/bin/python scripts/measure_activities.py [--extra-args "..."]
"""

import argparse
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import measure_understanding as mu  # noqa: E402

LABELS = os.path.join(mu.DATA, "labels", "mocap6_cmu")
FOX = [("cmu_14_14_exercise.bvh", "14_14", "tuned on"), ("cmu_14_20_exercise.bvh", "14_20", "checked")]
WINDOW = 12  # frames per label window (120 Hz -> 10 fps)
TOLS = (1.0, 0.5)
CUT_TOL = 0.25
CMU_CONCAT = ("cmu14 jumpjack/updown ABAB", [("cmu_14_14_exercise.bvh", 0, 456), ("cmu_14_20_exercise.bvh", 1704, 2616),
                                             ("cmu_14_14_exercise.bvh", 0, 456), ("cmu_14_20_exercise.bvh", 1704, 2616)],
              "ABAB")


def true_boundaries(trial):
    with open(os.path.join(LABELS, f"truelabels_{trial}.txt")) as f:
        x = [int(v) for v in f.read().split()]
    return [WINDOW * i for i in range(1, len(x)) if x[i] != x[i - 1]]


def joint_angles(path, step=WINDOW):
    """Every rotation channel (radians, unwrapped), one sample per `step` frames (a label window's first
    frame by default), z-scored; constant channels dropped."""
    _, _, rows, ch = mu.read_bvh(path)
    idx = [i for i, (j, c) in enumerate(ch) if j and c.lower().endswith("rotation")]
    data = np.array([[float(r[i]) for i in idx] for r in rows if len(r) == len(ch)])
    x = np.unwrap(np.radians(data), axis=0)[::step]
    sd = x.std(axis=0)
    x = x[:, sd > 1e-9]
    return (x - x.mean(axis=0)) / x.std(axis=0)


def baselines(path, k):
    """Boundaries (frames) of Pelt(rbf, ln n), KernelCPD(rbf, true count) and evenly spaced cuts."""
    import ruptures as rpt

    x = joint_angles(path)
    n = len(x)
    pelt = pelt_windows(x)
    kcpd = rpt.KernelCPD(kernel="rbf").fit(x).predict(n_bkps=k)[:-1]
    even = [round(i * n / (k + 1)) for i in range(1, k + 1)]
    return {"Pelt": [WINDOW * b for b in pelt], "KernelCPD": [WINDOW * b for b in kcpd],
            "even": [WINDOW * b for b in even]}


def pelt_windows(x):
    """ruptures Pelt(rbf) with the penalty ln n on samples `x`: the boundaries, in samples."""
    import ruptures as rpt

    return rpt.Pelt(model="rbf").fit(x).predict(pen=float(np.log(len(x))))[:-1]


def activity_starts(doc):
    acts = doc["whole_body"].get("activities", []) if doc.get("whole_body") else []
    return acts, [a["start"] for a in acts[1:]]


def behaviour(extra):
    print()
    print(f"4. Behaviour changes: activity boundaries vs the Fox et al. labels (segment --episodes {' '.join(extra)})")
    print(f"{'take':14} {'':9} {'true':>4} {'method':10} {'found':>5}  " + "  ".join(
        f"{'P':>4} {'R':>4} {'F':>4} @{t:g}s" for t in TOLS))
    figures = {}
    pooled = {}  # (method, tol) -> [matched, predicted, true]
    for name, trial, role in FOX:
        path = os.path.join(mu.DATA, "bvh", name)
        truth = true_boundaries(trial)
        doc = mu.run_json(["segment", path, "--episodes", "--json"] + extra + mu.feasible_bodies(path))
        rate = doc["frame_rate"]
        acts, ours = activity_starts(doc)
        methods = {"mocapseg": ours}
        methods.update(baselines(path, len(truth)))
        for m, pred in methods.items():
            cells = []
            for t in TOLS:
                p, r, f = mu.prf(pred, truth, t * rate)
                figures[(trial, m, t)] = f
                acc = pooled.setdefault((m, t), [0, 0, 0])
                acc[0] += mu.match(pred, truth, t * rate)
                acc[1] += len(pred)
                acc[2] += len(truth)
                cells.append(f"{p:4.2f} {r:4.2f} {f:4.2f}      ")
            print(f"{trial:14} {role:9} {len(truth):4} {m:10} {len(pred):5}  " + "  ".join(cells))
        print(f"{'':14} truth (s): {' '.join(f'{b / rate:.1f}' for b in truth)}")
        print(f"{'':14} ours  (s): " + "; ".join(f"{a['id']}@{a['start_time']:.1f} {a['label']}" for a in acts))
    methods = sorted({m for m, _ in pooled}, key=lambda m: ["mocapseg", "Pelt", "KernelCPD", "even"].index(m))
    for m in methods:
        cells = []
        for t in TOLS:
            k, npred, ntrue = pooled[(m, t)]
            p = k / npred if npred else 0.0
            r = k / ntrue if ntrue else 0.0
            f = 2 * p * r / (p + r) if p + r else 0.0
            figures[("both", m, t)] = f
            cells.append(f"{p:4.2f} {r:4.2f} {f:4.2f}      ")
        print(f"{'both':14} {'pooled':9} {pooled[(m, TOLS[0])][2]:4} {m:10} {pooled[(m, TOLS[0])][1]:5}  " + "  ".join(cells))
    return figures


def covering_ids(acts, a, b, tol):
    return [x["id"] for x in acts if min(x["end"], b) - max(x["start"], a) > tol]


def known_cuts(tmp, extra):
    print()
    print(f"5. Known cuts: activity boundaries within +-{CUT_TOL} s of the true cuts (segment --episodes {' '.join(extra)})")
    print(f"{'take':28} {'frames':>6} {'cuts':>4} {'found':>5} {'P':>5} {'R':>5} {'F':>5}  repeats same activity ids")
    tp = npred = ntrue = 0
    same = total = 0
    for title, parts, pattern in mu.CONCATS + [CMU_CONCAT]:
        out = os.path.join(tmp, "act_" + title.split()[0].replace("/", "_") + ".bvh")
        cuts, lengths, rate = mu.write_concat([(os.path.join(mu.DATA, "bvh", p), a, b) for p, a, b in parts], out)
        doc = mu.run_json(["segment", out, "--episodes", "--json"] + extra + mu.feasible_bodies(out))
        acts, pred = activity_starts(doc)
        tol = CUT_TOL * rate
        p, r, f = mu.prf(pred, cuts, tol)
        m = mu.match(pred, cuts, tol)
        tp, npred, ntrue = tp + m, npred + len(pred), ntrue + len(cuts)
        starts = [0] + cuts
        ids = [covering_ids(acts, s, s + n, tol) for s, n in zip(starts, lengths)]
        reps = []
        for sym in sorted(set(pattern)):
            occ = [ids[i] for i, c in enumerate(pattern) if c == sym]
            ok = all(o == occ[0] for o in occ[1:])
            same += int(ok)
            total += 1
            reps.append(f"{sym}:{'yes' if ok else 'no'} {occ}")
        print(f"{title:28} {sum(lengths):6} {len(cuts):4} {len(pred):5} {p:5.2f} {r:5.2f} {f:5.2f}  " + "; ".join(reps))
        print(f"{'':28} cuts (s): {' '.join(f'{c / rate:.2f}' for c in cuts)}; activities: "
              + " ".join(f"{a['id']}@{a['start_time']:.2f}" for a in acts))
    p = tp / npred if npred else 0.0
    r = tp / ntrue if ntrue else 0.0
    f = 2 * p * r / (p + r) if p + r else 0.0
    print(f"{'overall':28} {'':6} {ntrue:4} {npred:5} {p:5.2f} {r:5.2f} {f:5.2f}  repeats with the same ids: {same}/{total}")
    return p, r, f, same, total


BANDAI = os.path.join(mu.DATA, "library", "bandai1")
CHAIN_LEN = 5
TUNE_STYLE_COUNT = 7


def bandai_takes():
    """{style: {content: first take file}} of bandai1 (file names dataset-1_<content>_<style>_<nnn>.bvh)."""
    out = {}
    for f in sorted(os.listdir(BANDAI)):
        if f.endswith(".bvh") and f.count("_") == 3:
            _, content, style, _ = f[:-4].split("_")
            out.setdefault(style, {}).setdefault(content, f)
    return out


def chains(tmp, extra):
    """Part C; returns {(group, method, tol): F} for groups "tuned", "held out", "all"."""
    import random

    print()
    print(f"6. Content chains: {CHAIN_LEN} Bandai takes of different contents in one style, end to end "
          f"(segment --episodes {' '.join(extra)})")
    takes = bandai_takes()
    styles = sorted(takes)
    tuned = set(styles[:TUNE_STYLE_COUNT])
    acc = {}  # (group, method, tol) -> [matched, predicted, true]
    for k, style in enumerate(styles):
        pick = random.Random(k).sample(sorted(takes[style]), CHAIN_LEN)
        out = os.path.join(tmp, f"chain_{style}.bvh")
        # the hips' ground path made continuous: each take starts where the last ended
        cuts, _, rate = mu.write_concat([(os.path.join(BANDAI, takes[style][c]), 0, None) for c in pick], out,
                                        continuous=(("Hips", "Xposition"), ("Hips", "Zposition")), time_tol=1e-6)
        doc = mu.run_json(["segment", out, "--episodes", "--json"] + extra)
        _, ours = activity_starts(doc)
        step = max(1, round(rate / 10))  # 10 fps, as part A's baseline
        found = {"mocapseg": ours, "Pelt": [step * b for b in pelt_windows(joint_angles(out, step))]}
        group = "tuned" if style in tuned else "held out"
        print(f"   {style:14} {group:8} {' '.join(pick)}: cuts (s) {' '.join(f'{c / rate:.1f}' for c in cuts)}; "
              + "; ".join(f"{m} {' '.join(f'{c / rate:.1f}' for c in p)}" for m, p in found.items()))
        for m, pred in found.items():
            for t in TOLS:
                for g in (group, "all"):
                    a = acc.setdefault((g, m, t), [0, 0, 0])
                    a[0] += mu.match(pred, cuts, t * rate)
                    a[1] += len(pred)
                    a[2] += len(cuts)
    fig = {}
    print(f"   {'styles':10} {'method':10} {'true':>4} {'found':>5}  " + "  ".join(
        f"{'P':>4} {'R':>4} {'F':>4} @{t:g}s" for t in TOLS))
    for g in ("tuned", "held out", "all"):
        for m in ("mocapseg", "Pelt"):
            cells = []
            for t in TOLS:
                k, npred, ntrue = acc[(g, m, t)]
                p = k / npred if npred else 0.0
                r = k / ntrue if ntrue else 0.0
                f = 2 * p * r / (p + r) if p + r else 0.0
                fig[(g, m, t)] = f
                cells.append(f"{p:4.2f} {r:4.2f} {f:4.2f}      ")
            print(f"   {g:10} {m:10} {acc[(g, m, 1.0)][2]:4} {acc[(g, m, 1.0)][1]:5}  " + "  ".join(cells))
    return fig


def run(tmp, extra):
    """All three parts; returns (behaviour figures, known-cut (P, R, F, same, total), chain figures)."""
    return behaviour(extra), known_cuts(tmp, extra), chains(tmp, extra)


def summary(fig, cuts, chain=None):
    parts = []
    for trial in [t for _, t, _ in FOX] + ["both"]:
        parts.append(f"{trial} F@1s {fig[(trial, 'mocapseg', 1.0)]:.2f} (Pelt {fig[(trial, 'Pelt', 1.0)]:.2f}, "
                     f"KernelCPD {fig[(trial, 'KernelCPD', 1.0)]:.2f}, even {fig[(trial, 'even', 1.0)]:.2f}) "
                     f"F@0.5s {fig[(trial, 'mocapseg', 0.5)]:.2f}")
    text = ("activities: " + "; ".join(parts)
            + f"; known cuts F {cuts[2]:.2f}, repeats same activity ids {cuts[3]}/{cuts[4]}")
    if chain:
        text += "; content chains F@1s " + ", ".join(
            f"{g} {chain[(g, 'mocapseg', 1.0)]:.2f} (Pelt {chain[(g, 'Pelt', 1.0)]:.2f})"
            for g in ("tuned", "held out", "all"))
    return text


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--extra-args", default="", help="extra arguments for the --episodes runs")
    args = ap.parse_args()
    mu.ensure_binary()
    with tempfile.TemporaryDirectory() as tmp:
        fig, cuts, chain = run(tmp, args.extra_args.split())
    print()
    print("summary: " + summary(fig, cuts, chain))
    return 0


if __name__ == "__main__":
    sys.exit(main())
