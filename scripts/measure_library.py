#!/usr/bin/env python3
"""The library's vocabulary measured against labels (`mocapseg library build` with its defaults).

A. Bandai Namco (../shared/data/library/bandai1: 174 takes, 16 contents in up to 15 styles, one skeleton).
   - Cross-style precision@1 of `similar`: for each take, its most similar take of another style shares its
     content. Counted over the takes that have a take of their content in another style (the other figure
     counts every take). The distance's group weights (path 8, contacts 4) were chosen on the first seven
     styles in alphabetical order (TUNE_STYLES): reported apart for them and for the other eight.
   - NMI of each take's dominant motion (by frames) against its content.
   - The peer, in the same run: a 1-NN on per-take means, standard deviations and mean absolute frame
     differences of every rotation channel (z-scored over the library), as the issue describes it.
B. CMU 14_14 and 14_20 (the Fox et al. labels, 12 exercises shared by both takes) built as one library:
   cross-take Hamming distance at the labels' 10 fps windows after one optimal one-to-one matching of motion
   ids to labels over both takes (Hungarian; a window whose id is matched to no label counts as wrong).
   The peer: hmmlearn GaussianHMM (diagonal covariances, told the true number of labels, seeds 0-4, the
   best and the median reported) on the same windows' z-scored joint angles (every rotation channel,
   unwrapped, one sample per window), fitted on both takes together. No parameter of the library was
   chosen on these takes.
D. Repetition: whether repeated cycles get the same motion. For the two CMU exercise takes and the walks
   (pymo, CMU 131, Xia, 20tab mocapbank), built as one library: every whole-body episode (one cycle: a
   jumping jack, a stride) of every activity with at least three, described as a clip of its own and given
   its nearest motion (`examples/library_cycles.rs`); the share of cycles that get their activity's most
   common motion, and the share of consecutive cycles within the library's motion distance of each other.
   This is the comparison the library makes (time-weighted statistics of the segments, which tolerates cuts
   that fall a few frames apart), where primitive-string equality holds for 0.39 of repeated gait cycles.
C. Speed and memory: `library build` on bandai1 against `batch --episodes` on the same files (whole
   process, medians of RUNS runs alternated; peak RSS from /usr/bin/time when present).

Usage: .venv/bin/python scripts/measure_library.py [--runs N]
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from collections import Counter

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import measure_understanding as mu  # noqa: E402

BANDAI = os.path.join(mu.DATA, "library", "bandai1")
LABELS = os.path.join(mu.DATA, "labels", "mocap6_cmu")
FOX = [("cmu_14_14_exercise.bvh", "14_14"), ("cmu_14_20_exercise.bvh", "14_20")]
WINDOW = 12
TUNE_STYLES = None  # the first seven styles, alphabetically (set in bandai())


def content_style(path):
    parts = os.path.basename(path).rsplit(".", 1)[0].split("_")
    return parts[1], parts[2]


def build(inputs, out, extra=()):
    p = subprocess.run([mu.BIN, "library", "build", *inputs, "-o", out, *extra], capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"library build failed: {p.stderr.strip()}")
    with open(os.path.join(out, "library.json")) as f:
        return json.load(f), p.stderr.strip().splitlines()[-1]


def p_at_1(takes, nearest, mask=None):
    """nearest(i) -> index of the most similar take of another style; over takes with a same-content take
    in another style (and in mask)."""
    ok = n = 0
    cs = [content_style(t) for t in takes]
    for i, (c, s) in enumerate(cs):
        if mask is not None and not mask(s):
            continue
        if not any(c2 == c and s2 != s for c2, s2 in cs):
            continue
        j = nearest(i)
        n += 1
        ok += j is not None and cs[j][0] == c
    return ok / n if n else 0.0, ok, n


def nmi(pairs):
    def h(xs):
        cnt = Counter(xs)
        n = len(xs)
        return -sum(v / n * math.log(v / n) for v in cnt.values())
    a = [p[0] for p in pairs]
    b = [p[1] for p in pairs]
    hj = h(pairs)
    ha, hb = h(a), h(b)
    return 2 * (ha + hb - hj) / (ha + hb) if ha + hb else 0.0


def channel_stats(path):
    """Per rotation channel: mean, std and mean absolute frame difference (radians, unwrapped)."""
    _, _, rows, ch = mu.read_bvh(path)
    idx = [i for i, (j, c) in enumerate(ch) if j and c.lower().endswith("rotation")]
    x = np.array([[float(r[i]) for i in idx] for r in rows if len(r) == len(ch)])
    x = np.unwrap(np.radians(x), axis=0)
    return np.concatenate([x.mean(0), x.std(0), np.abs(np.diff(x, axis=0)).mean(0)])


def bandai(tmp):
    global TUNE_STYLES
    files = sorted(os.path.join(BANDAI, f) for f in os.listdir(BANDAI) if f.endswith(".bvh"))
    styles = sorted({content_style(f)[1] for f in files})
    TUNE_STYLES = set(styles[:7])
    lib, line = build([BANDAI], os.path.join(tmp, "bandai"))
    takes = [t["input"] for t in lib["takes"]]
    index = {t: i for i, t in enumerate(takes)}

    def ours(i):
        s = content_style(takes[i])[1]
        for x in lib["takes"][i]["similar"]:
            if content_style(x["input"])[1] != s:
                return index[x["input"]]
        return None

    feats = np.array([channel_stats(t) for t in takes])
    sd = feats.std(0)
    z = (feats - feats.mean(0)) / np.where(sd > 1e-12, sd, 1.0)
    d = ((z[:, None, :] - z[None, :, :]) ** 2).sum(-1)

    def peer(i):
        s = content_style(takes[i])[1]
        order = np.argsort(d[i])
        for j in order:
            if j != i and content_style(takes[j])[1] != s:
                return int(j)
        return None

    print("A. Bandai Namco library: cross-style precision@1 of the most similar take (content shared)")
    print(f"   {line}")
    print(f"   {'':28} {'tuned styles':>14} {'held-out styles':>16} {'all':>14}")
    out = {}
    for name, f in [("mocapseg library (similar)", ours), ("1-NN channel statistics", peer)]:
        cells = []
        for m in [lambda s: s in TUNE_STYLES, lambda s: s not in TUNE_STYLES, None]:
            p, ok, n = p_at_1(takes, f, m)
            cells.append(f"{p:.3f} ({ok}/{n})")
        out[name] = cells
        print(f"   {name:28} {cells[0]:>14} {cells[1]:>16} {cells[2]:>14}")
    every = sum(1 for i in range(len(takes)) if (j := ours(i)) is not None
                and content_style(takes[j])[0] == content_style(takes[i])[0]) / len(takes)
    print(f"   over every take (those whose content has no other style count as misses): {every:.3f}")
    dom = []
    for t in lib["takes"]:
        w = Counter()
        for a in t["activities"]:
            w[a["motion"]] += a["end"] - a["start"]
        if w:
            dom.append((content_style(t["input"])[0], w.most_common(1)[0][0]))
    print(f"   NMI of each take's dominant motion against its content: {nmi(dom):.3f} "
          f"({len(lib['motions'])} motions, {len({c for c, _ in dom})} contents)")
    conf = Counter()
    for i in range(len(takes)):
        j = ours(i)
        if j is not None and content_style(takes[j])[0] != content_style(takes[i])[0]:
            conf[(content_style(takes[i])[0], content_style(takes[j])[0])] += 1
    print("   most frequent confusions: " + ", ".join(f"{a}->{b} {n}" for (a, b), n in conf.most_common(6)))
    return out, nmi(dom)


def window_labels(trial):
    with open(os.path.join(LABELS, f"truelabels_{trial}.txt")) as f:
        return [int(v) for v in f.read().split()]


def hamming(pred_by_take, truth_by_take):
    from scipy.optimize import linear_sum_assignment

    pred = [p for t in pred_by_take for p in t]
    truth = [x for t in truth_by_take for x in t]
    ids = sorted(set(pred))
    labels = sorted(set(truth))
    m = np.zeros((len(ids), len(labels)))
    for p, x in zip(pred, truth):
        m[ids.index(p), labels.index(x)] += 1
    r, c = linear_sum_assignment(-m)
    return 1.0 - m[r, c].sum() / len(truth)


def cmu(tmp):
    from hmmlearn.hmm import GaussianHMM

    import measure_activities as ma

    paths = [os.path.join(mu.DATA, "bvh", n) for n, _ in FOX]
    lib, line = build(paths, os.path.join(tmp, "cmu"))
    pred, truth, feats = [], [], []
    for path, (_, trial) in zip(paths, FOX):
        labels = window_labels(trial)
        t = next(t for t in lib["takes"] if t["input"] == path)
        ids = []
        for w in range(len(labels)):
            f = w * WINDOW
            a = next((a for a in t["activities"] if a["start"] <= f < a["end"]), None)
            ids.append(-1 if a is None else a["motion"])
        pred.append(ids)
        truth.append(labels)
        feats.append(ma.joint_angles(path)[: len(labels)])
    ours = hamming(pred, truth)
    k = len({x for t in truth for x in t})
    x = np.concatenate(feats)
    lengths = [len(f) for f in feats]
    hmm = []
    for seed in range(5):
        model = GaussianHMM(n_components=k, covariance_type="diag", n_iter=100, random_state=seed)
        model.fit(x, lengths)
        states = model.predict(x, lengths)
        split = np.split(states, np.cumsum(lengths)[:-1])
        hmm.append(hamming([list(s) for s in split], [t[: len(s)] for t, s in zip(truth, split)]))
    print()
    print("B. CMU 14_14 + 14_20 built as one library: cross-take Hamming distance (one optimal matching)")
    print(f"   {line}")
    n_motions = len({i for t in pred for i in t})
    print(f"   mocapseg library: {ours:.3f} ({n_motions} motions over the two takes; {k} labels)")
    print(f"   GaussianHMM (diag, {k} states, seeds 0-4): best {min(hmm):.3f}, median {np.median(hmm):.3f}")
    return ours, min(hmm), float(np.median(hmm))


def repetition(tmp):
    files = [os.path.join(mu.DATA, "bvh", f) for f in ["cmu_14_14_exercise.bvh", "cmu_14_20_exercise.bvh",
                                                       "pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", "cmu_131_01_bvh11.bvh",
                                                       "xia_angry_13_000.bvh", "20tab_mocapbank.bvh"]]
    out = os.path.join(tmp, "repetition")
    build(files, out)
    example = os.path.join(mu.ROOT, "target", "release", "examples", "library_cycles")
    # always: a no-op when it is up to date, and an example built before a change would measure the old code
    subprocess.run(["cargo", "build", "--release", "--quiet", "--example", "library_cycles"], cwd=mu.ROOT,
                   check=True)
    p = subprocess.run([example, out, *files], capture_output=True, text=True, check=True)
    print()
    print("D. Repetition: repeated cycles (whole-body episodes of one activity, >= 3) and their motions")
    same = close = close2 = n = 0
    for line in p.stdout.splitlines():
        t = json.loads(line)
        for a in t["activities"]:
            n += a["cycles"]
            same += a["same_motion"] * a["cycles"]
            close += a["consecutive_within_distance"] * a["cycles"]
            close2 += a["next_but_one_within_distance"] * a["cycles"]
            print(f"   {os.path.basename(t['input']):38} frames {a['activity'][0]:5}-{a['activity'][1]:5} "
                  f"cycles {a['cycles']:3}  same motion {a['same_motion']:.2f}  within distance: the next "
                  f"{a['consecutive_within_distance']:.2f}, the next but one {a['next_but_one_within_distance']:.2f}")
    if n:
        print(f"   over {n} cycles: same motion {same / n:.2f}; within the motion distance of the next cycle "
              f"{close / n:.2f}, of the next but one (a walk's steps alternate sides) {close2 / n:.2f}")
    return (same / n, close / n, close2 / n) if n else (0.0, 0.0, 0.0)


def peak_rss_kb(args):
    if not os.path.exists("/usr/bin/time"):
        return None
    p = subprocess.run(["/usr/bin/time", "-f", "%M", *args], capture_output=True, text=True)
    try:
        return int(p.stderr.strip().splitlines()[-1])
    except (ValueError, IndexError):
        return None


def speed(tmp, runs):
    size = sum(os.path.getsize(os.path.join(BANDAI, f)) for f in os.listdir(BANDAI))
    cmds = {
        "library build": [mu.BIN, "library", "build", BANDAI, "-o", os.path.join(tmp, "speed-lib")],
        "batch --episodes": [mu.BIN, "batch", BANDAI, "-o", os.path.join(tmp, "speed-batch"), "--episodes",
                             "--force"],
    }
    times = {k: [] for k in cmds}
    for _ in range(runs):
        for k, c in cmds.items():
            t0 = time.perf_counter()
            subprocess.run(c, capture_output=True, check=False)
            times[k].append(time.perf_counter() - t0)
    merge_times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([mu.BIN, "library", "merge", os.path.join(tmp, "speed-lib"), "-o",
                        os.path.join(tmp, "speed-merged")], capture_output=True, check=True)
        merge_times.append(time.perf_counter() - t0)
    print()
    print(f"C. Speed on bandai1 ({size / 1e6:.1f} MB, whole process, medians of {runs}, alternated)")
    med = {k: float(np.median(v)) for k, v in times.items()}
    for k, c in cmds.items():
        rss = peak_rss_kb(c)
        print(f"   {k:18} {med[k]:6.2f} s  {size / 1e6 / med[k]:6.1f} MB/s  peak RSS "
              f"{'?' if rss is None else f'{rss / 1024:.0f} MB'}")
    m = float(np.median(merge_times))
    print(f"   library merge      {m:6.3f} s  ({med['library build'] / m:.0f}x faster than the build)")
    print(f"   library build / batch --episodes: {med['library build'] / med['batch --episodes']:.2f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--no-speed", action="store_true")
    args = ap.parse_args()
    mu.ensure_binary()
    with tempfile.TemporaryDirectory() as tmp:
        a, n = bandai(tmp)
        ours, best, median = cmu(tmp)
        rep = repetition(tmp)
        if not args.no_speed:
            speed(tmp, args.runs)
    print()
    print(f"summary: bandai P@1 {a['mocapseg library (similar)'][2]} (peer {a['1-NN channel statistics'][2]}), "
          f"NMI {n:.3f}; cmu cross-take Hamming {ours:.3f} (HMM best {best:.3f}, median {median:.3f}); "
          f"repeated cycles with their activity's motion {rep[0]:.2f}, within distance of the next {rep[1]:.2f}, "
          f"of the next but one {rep[2]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
