#!/usr/bin/env python3
"""Measured on real motion: how well mocapseg's key frames, primitives and episodes match what is known
about real captures. Prints tables and one summary line with three figures:

1. Gait events (C3D files in ../shared/data/c3d that carry foot-strike / foot-off events): the fraction of
   events within +-2 frames of a key frame (segment boundary) of that foot's body, against evenly spaced key
   frames of the same count and against the exact expected hit rate of uniformly random key frames.
1c. The same events against the starts and ends of the floor contacts (`contacts` in `segment --json`, the
   defaults) of the bodies holding that side's foot markers, against the exact chance of as many random
   frames; reported apart for the two takes the contacts' speed was chosen on (CONTACT_TUNED) and the rest.
2. Known cuts (BVH clips of different actions on one skeleton, concatenated A B A B): precision, recall and F
   of episode boundaries within +-0.25 s of the true cuts, and whether the repeats of a clip get the same
   episode ids. Whole-body episodes are cycles (one stride, one kick) by default, so most of their
   boundaries are inside a clip and precision is not what they are for: recall says whether the cuts are
   among them; activities (part 5) are the level scored by P/R/F against the cuts.
3b. (held out) The same on the exercise sets of the two Fox-labelled CMU takes: cycles from the joint
   channel that varies most in each labelled stretch longer than 4 s; that joint's body and its mirror.
2b. Whole-body episodes on every BVH take longer than 10 s: how many, their median length, and the share of
   them whose id recurs.
3. Repetition (walking takes): gait cycles from the hip flexion angle (its peaks, one per cycle); the
   fraction of cycles whose per-body primitive string equals the previous cycle's, against the same
   figure with the symbols shuffled among that body's segments. A cycle's string is the body's primitive
   occurrences (runs of adjacent segments with one symbol) whose middle frame falls in the cycle.

7. (scripts/measure_library.py part D) the repeated cycles of six takes built as one library: how often a
   cycle's motion is its activity's, and consecutive cycles within the motion distance of each other.
4. and 5. (scripts/measure_activities.py): whole-body activity boundaries against the Fox et al. labels of
   two CMU exercise takes, beside ruptures Pelt / KernelCPD / evenly spaced cuts, and against known cuts.

Rules fixed before looking at the results (the same for every file):
- Foot bodies: per side, the heel and toe markers (HEE, TOE, .TO, FT1-3 after the subject prefix); the
  ankle marker (ANK) joins only if fewer than two of those exist. One parentless body per foot (it rotates
  about its own centroid), written to a marker-set JSON.
- K per foot = 2 x (that foot's strike/off events) segments, so K-1 interior key frames.
- Event frame = round(t * rate - (first_frame - 1)) (C3D clock starts at first_frame / rate).
- The s02 files are one capture in six encodings (dec/pc/sgi, int/real): only s02_pc_real is counted.
- Cuts and repetition use the CLI's defaults (`segment --episodes`), nothing tuned.

- Bodies the default bound cannot fit (Bandai's joint_Root: its child Hips translates) are left out with
  a note; `segment` fails on the whole take otherwise.
- cmu_131_01's content is not stated anywhere; it is measured as a walk only because its hip angle is
  periodic (period found 1.5 s). The 1-s Bandai and Mixamo walks hold too few cycles to measure.

Usage: .venv/bin/python scripts/measure_understanding.py [--extra-args "..."] (extra args go to every
`segment --episodes` run of parts 2 and 3, for before/after comparisons: `--extra-args "--whole-body tuples"`
gives the whole-body episodes as they were before the consensus default). About 40 s on 2 busy cores.
Exits non-zero only if a run fails.
"""

import argparse
import json
import math
import os
import random
import re
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DATA = os.path.join(ROOT, "..", "shared", "data")
BIN = os.environ.get("MOCAPSEG_BIN") or os.path.join(ROOT, "target", "release", "mocapseg")
TOL_FRAMES = 2
TOL_SECONDS = 0.25


def ensure_binary():
    # always: a no-op when it is up to date, and a binary built before a change would measure the old code
    subprocess.run(["cargo", "build", "--release", "--quiet"], cwd=ROOT, check=True)


def run_json(args):
    p = subprocess.run([BIN] + args, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"mocapseg {' '.join(args)} failed: {p.stderr.strip()}")
    return json.loads(p.stdout)


# ---------------------------------------------------------------------------------------------- part 1


def marker_key(label):
    return label.split(":")[-1].upper()


def foot_markers(labels, side):
    """Heel/toe markers of one side (labels as in the file); ankle only if fewer than two."""
    keys = {marker_key(l): l for l in labels}
    core = [side + s for s in ("HEE", "TOE", ".TO", "FT1", "FT2", "FT3")]
    found = [keys[k] for k in core if k in keys]
    if len(found) < 2 and side + "ANK" in keys:
        found.append(keys[side + "ANK"])
    return found


def foot_event(ev):
    """(side, kind) of a foot-strike / foot-off event, else None."""
    text = f"{ev.get('context', '')} {ev.get('label', '')}".strip().upper()
    m = re.fullmatch(r"(LEFT|RIGHT)\s+FOOT (STRIKE|OFF)", text)
    if m:
        return m.group(1)[0], "strike" if m.group(2) == "STRIKE" else "off"
    m = re.fullmatch(r"([LR])(HS|IC|TO|FO)", text)
    if m:
        return m.group(1), "strike" if m.group(2) in ("HS", "IC") else "off"
    return None


def random_hit_probability(frames, keys, event):
    """P(at least one of `keys` distinct key frames drawn uniformly from 1..frames-1 is within tol)."""
    n = frames - 1
    w = sum(1 for k in range(max(1, event - TOL_FRAMES), min(frames - 1, event + TOL_FRAMES) + 1))
    if keys <= 0:
        return 0.0
    if keys > n - w:
        return 1.0
    return 1.0 - math.comb(n - w, keys) / math.comb(n, keys)


def hits(keyframes, events):
    return sum(1 for e in events if any(abs(k - e) <= TOL_FRAMES for k in keyframes))


def gait_takes():
    """The C3D files with foot events (s02 counted once): (name, path, inspect JSON, frames per side)."""
    files = []
    with open(os.path.join(DATA, "labels", "c3d_events.tsv")) as f:
        for line in f.readlines()[1:]:
            name = line.split("\t")[0]
            if name not in files:
                files.append(name)
    for name in files:
        if re.match(r"c3dorg-s02_(dec|sgi)_|c3dorg-s02_pc_int", name):
            continue  # the same capture as s02_pc_real
        path = os.path.join(DATA, "c3d", name)
        info = run_json(["inspect", "--json", path])
        rate, first, frames = info["frame_rate"], info["first_frame"], info["frames"]
        events = {"L": [], "R": []}
        for ev in info["events"]:
            fe = foot_event(ev)
            if fe is None:
                continue
            frame = round(ev["time"] * rate - (first - 1))
            if 0 <= frame < frames:
                events[fe[0]].append(frame)
        yield name, path, info, events


def gait_events(tmp):
    rows = []
    skipped = []
    totals = {"events": 0, "seg": 0, "even": 0, "rand": 0.0}
    for name, path, info, events in gait_takes():
        frames = info["frames"]
        bodies = []
        for side in "LR":
            m = foot_markers(info["markers"], side)
            if events[side] and len(m) >= 2:
                bodies.append({"name": f"{side}_foot", "markers": m})
        if not bodies:
            skipped.append(f"{name} (no labelled foot markers)" if any(events.values()) else name)
            continue
        set_path = os.path.join(tmp, name + ".bodies.json")
        with open(set_path, "w") as f:
            json.dump({"name": "feet", "bodies": bodies}, f)
        for b in bodies:
            side = b["name"][0]
            ev = sorted(events[side])
            k = 2 * len(ev)
            doc = run_json(
                ["segment", path, "--model", "newton", "--bodies", set_path, "--body", b["name"],
                 "--segments", str(k), "--json"]
            )
            body = doc["bodies"][0]
            keys = [s["start"] for s in body["segments"][1:]]
            even = [round(i * frames / k) for i in range(1, k)]
            h, he = hits(keys, ev), hits(even, ev)
            hr = sum(random_hit_probability(frames, len(keys), e) for e in ev)
            rows.append((name, b["name"], "+".join(marker_key(x) for x in b["markers"]), frames, len(ev), k,
                         h, he, hr))
            totals["events"] += len(ev)
            totals["seg"] += h
            totals["even"] += he
            totals["rand"] += hr
    print(f"1. Gait events within +-{TOL_FRAMES} frames of a key frame of the foot's body (newton, K = 2 x events)")
    print(f"{'file':44} {'body':7} {'markers':16} {'frames':>6} {'ev':>3} {'K':>3} {'seg':>7} {'even':>7} {'random':>7}")
    for r in rows:
        n = r[4]
        print(f"{r[0]:44} {r[1]:7} {r[2]:16} {r[3]:6} {n:3} {r[5]:3} {r[6] / n:7.2f} {r[7] / n:7.2f} {r[8] / n:7.2f}")
    n = max(totals["events"], 1)
    print(f"{'overall':44} {'':7} {'':16} {'':6} {totals['events']:3} {'':3} {totals['seg'] / n:7.2f} "
          f"{totals['even'] / n:7.2f} {totals['rand'] / n:7.2f}")
    for s in skipped:
        print(f"   skipped: {s}")
    return totals["seg"] / n, totals["even"] / n, totals["rand"] / n


def gait_events_default(extra):
    """Part 1 as a user gets it: `segment FILE --json` with the defaults (automatic bodies, L-inf 0.02 m).
    A side's foot bodies are every body holding one of that side's foot markers (rotation or point bodies);
    their key frames are the union of those bodies' segment starts. Chance: the same number of distinct key
    frames drawn uniformly (exact, per event)."""
    rows = []
    totals = {"events": 0, "hits": 0, "rand": 0.0}
    for name, path, info, events in gait_takes():
        frames = info["frames"]
        if not any(events.values()):
            continue
        try:
            doc = run_json(["segment", path, "--json"] + extra)
        except RuntimeError as e:  # the defaults failed the take (as they did before issue #11): its events miss
            print(f"   {name}: {str(e).splitlines()[-1][:120]}")
            doc = {"bodies": []}
        for side in "LR":
            feet = set(foot_markers(info["markers"], side))
            if not events[side] or not feet:
                continue
            bodies = [b for b in doc["bodies"] if feet & set(b["markers"])]
            keys = sorted({s["start"] for b in bodies for s in b["segments"][1:]})
            ev = sorted(events[side])
            h = hits(keys, ev)
            hr = sum(random_hit_probability(frames, len(keys), e) for e in ev)
            rows.append((name, side, ",".join(b["name"] for b in bodies)[:30], frames, len(ev), len(keys), h, hr))
            totals["events"] += len(ev)
            totals["hits"] += h
            totals["rand"] += hr
    print(f"1b. Gait events within +-{TOL_FRAMES} frames of a key frame of that side's foot bodies, default bodies and solver")
    print(f"{'file':44} {'side':4} {'bodies':30} {'frames':>6} {'ev':>3} {'keys':>4} {'hit':>6} {'chance':>6}")
    for r in rows:
        n = r[4]
        print(f"{r[0]:44} {r[1]:4} {r[2]:30} {r[3]:6} {n:3} {r[5]:4} {r[6] / n:6.2f} {r[7] / n:6.2f}")
    n = max(totals["events"], 1)
    print(f"{'overall':44} {'':4} {'':30} {'':6} {totals['events']:3} {'':4} {totals['hits'] / n:6.2f} {totals['rand'] / n:6.2f}")
    return totals["hits"] / n, totals["rand"] / n


CONTACT_TUNED = ("c3dorg-s00_vicon_pyCGM2_CGM24_Walking01.c3d", "c3dorg-s03_gait-pig.c3d")


def gait_contacts(extra):
    """Part 1c: the same events against the ends of that side's foot bodies' contacts (`contacts` in
    `segment --json`, default bodies): a contact's start is a foot strike, its end a foot off; either end
    within +-TOL_FRAMES frames of an event counts. Chance: the same number of distinct frames drawn
    uniformly (exact, per event). The contacts' speed threshold was chosen on CONTACT_TUNED; the other takes
    are held out, and reported apart."""
    rows = []
    totals = {True: [0, 0, 0.0], False: [0, 0, 0.0]}
    for name, path, info, events in gait_takes():
        frames = info["frames"]
        if not any(events.values()):
            continue
        doc = run_json(["segment", path, "--json"] + extra)
        for side in "LR":
            feet = set(foot_markers(info["markers"], side))
            if not events[side] or not feet:
                continue
            bodies = [b for b in doc["bodies"] if feet & set(b["markers"])]
            keys = sorted({f for b in bodies for c in b.get("contacts", []) for f in (c["start"], c["end"])
                           if 0 < f < frames})
            ev = sorted(events[side])
            h = hits(keys, ev)
            hr = sum(random_hit_probability(frames, len(keys), e) for e in ev)
            tuned = name in CONTACT_TUNED
            rows.append((name + (" (tuned)" if tuned else ""), side, frames, len(ev), len(keys), h, hr))
            t = totals[tuned]
            t[0] += len(ev)
            t[1] += h
            t[2] += hr
    print(f"1c. Gait events within +-{TOL_FRAMES} frames of a contact start or end of that side's foot bodies, defaults")
    print(f"{'file':52} {'side':4} {'frames':>6} {'ev':>3} {'ends':>4} {'hit':>6} {'chance':>6}")
    for r in rows:
        print(f"{r[0]:52} {r[1]:4} {r[2]:6} {r[3]:3} {r[4]:4} {r[5] / r[3]:6.2f} {r[6] / r[3]:6.2f}")
    out = {}
    for tuned, label in ((True, "tuned on"), (False, "held out"), (None, "all")):
        t = [sum(x) for x in zip(totals[True], totals[False])] if tuned is None else totals[tuned]
        n = max(t[0], 1)
        out[label] = (t[1] / n, t[2] / n, t[0])
        print(f"{label:52} {'':4} {'':6} {t[0]:3} {'':4} {t[1] / n:6.2f} {t[2] / n:6.2f}")
    return out


# ---------------------------------------------------------------------------------------------- BVH helpers


def read_bvh(path):
    with open(path, newline="") as f:
        text = f.read().replace("\r\n", "\n").replace("\r", "\n")
    head, motion = text.split("MOTION", 1)
    lines = [l for l in motion.strip().split("\n") if l.strip()]
    frame_time = float(lines[1].split(":")[1])
    rows = [l.split() for l in lines[2:]]
    channels = []  # (joint, channel name)
    joint = None
    for l in head.split("\n"):
        t = l.split()
        if t and t[0] in ("ROOT", "JOINT"):
            joint = t[1]
        elif t and t[0] == "End":
            joint = None
        elif t and t[0] == "CHANNELS":
            channels += [(joint, c) for c in t[2:]]
    return head, frame_time, rows, channels


def write_concat(parts, out, continuous=(), time_tol=1e-4):
    """parts: (path, first row, last row exclusive or None) clips sharing channel layout; the first's
    hierarchy. `continuous`: (joint, channel) pairs (positions) each clip is shifted along so that it starts
    where the last one ended. Returns (cut frames, clip lengths, rate)."""
    head0, ft0, _, ch0 = read_bvh(parts[0][0])
    moved = [i for i, c in enumerate(ch0) if c in continuous]
    rows, cuts, lengths = [], [], []
    for path, a, b in parts:
        _, ft, r, ch = read_bvh(path)
        if [c[1] for c in ch] != [c[1] for c in ch0] or [c[0] for c in ch] != [c[0] for c in ch0]:
            raise RuntimeError(f"{path}: channels differ from {parts[0][0]}")
        if abs(ft - ft0) > time_tol:
            raise RuntimeError(f"{path}: frame time {ft} differs from {ft0}")
        clip = r[a:b]
        if rows and moved:
            shift = [float(rows[-1][i]) - float(clip[0][i]) for i in moved]
            clip = [list(x) for x in clip]
            for x in clip:
                for i, d in zip(moved, shift):
                    x[i] = "%.5f" % (float(x[i]) + d)
        if rows:
            cuts.append(len(rows))
        lengths.append(len(clip))
        rows += clip
    with open(out, "w") as f:
        f.write(head0.rstrip("\n") + "\nMOTION\n")
        f.write(f"Frames: {len(rows)}\nFrame Time: {ft0}\n")
        for r in rows:
            f.write(" ".join(r) + "\n")
    return cuts, lengths, 1.0 / ft0


# ---------------------------------------------------------------------------------------------- part 2


def feasible_bodies(path):
    """`--body` arguments for every body except those the default bound cannot fit (Bandai's joint_Root,
    whose child Hips translates: no rotation model fits that within 2 cm); empty when all fit."""
    p = subprocess.run([BIN, "segment", path, "--json"], capture_output=True, text=True)
    if p.returncode == 0:
        return []
    bad = re.search(r"body (\S+): no segmentation keeps", p.stderr)
    q = subprocess.run([BIN, "segment", path, "--body", "?", "--json"], capture_output=True, text=True)
    names = re.search(r"the bodies are: (.*)", q.stderr)
    if not bad or not names:
        raise RuntimeError(f"{path}: {p.stderr.strip()}")
    print(f"   ({os.path.basename(path)}: body {bad.group(1)} left out: the default bound cannot fit it)")
    out = []
    for n in names.group(1).strip().split(", "):
        if n != bad.group(1):
            out += ["--body", n]
    return out


def match(pred, truth, tol):
    """One-to-one greedy matching by distance; returns the number of matched pairs."""
    pairs = sorted((abs(p - t), i, j) for i, p in enumerate(pred) for j, t in enumerate(truth) if abs(p - t) <= tol)
    used_p, used_t, n = set(), set(), 0
    for _, i, j in pairs:
        if i not in used_p and j not in used_t:
            used_p.add(i)
            used_t.add(j)
            n += 1
    return n


def prf(pred, truth, tol):
    m = match(pred, truth, tol)
    p = m / len(pred) if pred else 0.0
    r = m / len(truth) if truth else 0.0
    f = 2 * p * r / (p + r) if p + r > 0 else 0.0
    return p, r, f


def episode_ids(episodes, a, b):
    """Episode ids covering frames [a, b), in order, each once per run."""
    out = []
    for e in episodes:
        if e["end"] > a and e["start"] < b:
            out.append(e["id"])
    return out


CONCATS = [
    ("xia-run/dme A B A B", [("xia_angry_13_000.bvh", 0, None), ("dme_cmu_example.bvh", 1, None),
                             ("xia_angry_13_000.bvh", 0, None), ("dme_cmu_example.bvh", 1, None)], "ABAB"),
    ("bandai kick walk kick walk", [("bandai1_kick_normal_001.bvh", 0, None), ("bandai1_walk_normal_002.bvh", 0, None),
                                    ("bandai1_kick_normal_001.bvh", 0, None), ("bandai1_walk_normal_002.bvh", 0, None)],
     "ABAB"),
]


def known_cuts(tmp, extra):
    print()
    print(f"2. Known cuts: episode boundaries within +-{TOL_SECONDS} s of the true cuts (segment --episodes {' '.join(extra)})")
    print(f"{'take':28} {'frames':>6} {'cuts':>4} {'source':12} {'found':>5} {'P':>5} {'R':>5} {'F':>5}  repeats same ids")
    tp = fp_n = tn = 0  # whole-body totals: matched, predicted, true
    rep_same = rep_total = 0
    for title, parts, pattern in CONCATS:
        out = os.path.join(tmp, title.split()[0].replace("/", "_") + ".bvh")
        cuts, lengths, rate = write_concat([(os.path.join(DATA, "bvh", p), a, b) for p, a, b in parts], out)
        frames = sum(lengths)
        doc = run_json(["segment", out, "--episodes", "--json"] + extra + feasible_bodies(out))
        tol = TOL_SECONDS * rate
        wb = doc["whole_body"]
        pred = [e["start"] for e in wb["episodes"][1:]]
        p, r, f = prf(pred, cuts, tol)
        m = match(pred, cuts, tol)
        tp, fp_n, tn = tp + m, fp_n + len(pred), tn + len(cuts)
        starts = [0] + cuts
        ids = [episode_ids(wb["episodes"], s, s + n) for s, n in zip(starts, lengths)]
        reps = []
        if len({e["id"] for e in wb["episodes"]}) < 2:
            reps.append("one episode id only: not counted")
            rep_total += len(set(pattern))
        for sym in sorted(set(pattern)) if len(reps) == 0 else []:
            occ = [ids[i] for i, c in enumerate(pattern) if c == sym]
            same = all(o == occ[0] for o in occ[1:])
            reps.append(f"{sym}:{'yes' if same else 'no'} {occ}")
            rep_same += int(same)
            rep_total += 1
        print(f"{title:28} {frames:6} {len(cuts):4} {'whole_body':12} {len(pred):5} {p:5.2f} {r:5.2f} {f:5.2f}  "
              + "; ".join(reps))
        # per body: the mean over bodies, and key frames (segment boundaries) near the cuts
        fs, ks, nb = [], [], 0
        for b in doc["bodies"]:
            if len(b["segments"]) < 2:
                continue
            nb += 1
            bp = [e["start"] for e in b["episodes"][1:]]
            fs.append(prf(bp, cuts, tol))
            keys = [s["start"] for s in b["segments"][1:]]
            ks.append(sum(1 for c in cuts if any(abs(k - c) <= tol for k in keys)) / len(cuts))
        if fs:
            mp, mr, mf = (float(np.mean([x[i] for x in fs])) for i in range(3))
            print(f"{'':28} {'':6} {'':4} {'bodies mean':12} {'':5} {mp:5.2f} {mr:5.2f} {mf:5.2f}  "
                  f"({nb} bodies; key-frame recall of cuts {np.mean(ks):.2f})")
    p = tp / fp_n if fp_n else 0.0
    r = tp / tn if tn else 0.0
    f = 2 * p * r / (p + r) if p + r else 0.0
    print(f"{'overall (whole body)':28} {'':6} {tn:4} {'':12} {fp_n:5} {p:5.2f} {r:5.2f} {f:5.2f}  "
          f"repeats with the same ids: {rep_same}/{rep_total}")
    return p, r, f, rep_same, rep_total


def episodes_repeat(extra):
    """Whole-body episodes on every BVH take longer than 10 s: how many, how long, and how many of them
    are in an id that recurs (the repeats of a movement should share an id)."""
    print()
    print(f"2b. Whole-body episodes on the BVH takes longer than 10 s (segment --episodes {' '.join(extra)})")
    print(f"{'take':40} {'s':>6} {'episodes':>8} {'ids':>4} {'median s':>8} {'in a repeated id':>16}")
    shares, multi, total = [], 0, 0
    for name in sorted(os.listdir(os.path.join(DATA, "bvh"))):
        path = os.path.join(DATA, "bvh", name)
        if not name.endswith(".bvh"):
            continue
        _, ft, rows, _ = read_bvh(path)
        if len(rows) * ft <= 10.0:
            continue
        doc = run_json(["segment", path, "--episodes", "--json"] + extra + feasible_bodies(path))
        eps = doc["whole_body"]["episodes"]
        counts = {}
        for e in eps:
            counts[e["id"]] = counts.get(e["id"], 0) + 1
        rep = sum(1 for e in eps if counts[e["id"]] > 1) / len(eps) if eps else 0.0
        med = float(np.median([e["end_time"] - e["start_time"] for e in eps])) if eps else 0.0
        shares.append(rep)
        total += 1
        multi += int(len(eps) > 1)
        print(f"{name[:40]:40} {len(rows) * ft:6.1f} {len(eps):8} {len(counts):4} {med:8.2f} {rep:16.2f}")
    share = float(np.mean(shares)) if shares else 0.0
    print(f"{'overall':40} {'':6} {'':8} {'':4} {'':8} {share:16.2f}  ({multi} of {total} takes with more than one)")
    return share, multi, total


# ---------------------------------------------------------------------------------------------- part 3


def smooth(x, n):
    k = np.ones(n) / n
    return np.convolve(np.pad(x, (n // 2, n - 1 - n // 2), mode="edge"), k, mode="valid")


def gait_cycles(path):
    """Cycle boundaries (frames): peaks of the left hip's most varying rotation channel, one per period.

    The period is the lag of the autocorrelation's highest peak between 0.6 and 2 s; peaks are local maxima
    of the smoothed angle at least 0.7 periods apart. None when the take holds fewer than three cycles."""
    _, ft, rows, ch = read_bvh(path)
    rate = 1.0 / ft
    hip = [i for i, (j, c) in enumerate(ch) if j and re.search(r"^(Beta:)?(LeftUpLeg|LeftHip|LHip)$", j)
           and c.endswith("rotation")]
    if not hip:
        return None, rate
    data = np.array([[float(r[i]) for i in hip] for r in rows if len(r) == len(ch)])
    x = np.unwrap(np.radians(data), axis=0)
    x = x[:, int(np.argmax(x.std(axis=0)))]
    return periodic_peaks(x, rate, 0.6, 2.0), rate


def strings_per_cycle(segments, symbols, bounds):
    """Each cycle's primitive string: the body's primitive occurrences (runs of adjacent segments with one
    symbol, as the annotation's episodes read them) whose middle frame falls in the cycle."""
    runs = []
    for seg, sym in zip(segments, symbols):
        if runs and runs[-1][2] == sym:
            runs[-1][1] = seg["end"]
        else:
            runs.append([seg["start"], seg["end"], sym])
    out = []
    for a, b in zip(bounds, bounds[1:]):
        out.append(tuple(sym for st, en, sym in runs if a <= (st + en) / 2 < b))
    return out


def same_cycle(x, y):
    """Equal up to rotation: the same cyclic string (a segment whose start falls just before or after a
    cycle boundary moves from the end of one cycle's string to the start of the next)."""
    return len(x) == len(y) and (len(x) == 0 or any(x == y[i:] + y[:i] for i in range(len(y))))


def cyclic_fraction(strings):
    pairs = list(zip(strings, strings[1:]))
    return sum(1 for x, y in pairs if same_cycle(x, y)) / len(pairs) if pairs else 0.0


def repeat_fraction(strings):
    pairs = list(zip(strings, strings[1:]))
    return sum(1 for x, y in pairs if x == y) / len(pairs) if pairs else 0.0


LEG = re.compile(r"(Up)?Leg$|Foot$|ToeBase$|Hip$|Knee$|Ankle$|Thigh$|Shin$", re.I)
WALKS = ["pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh", "cmu_131_01_bvh11.bvh", "bandai1_walk_normal_002.bvh",
         "mixamo_beta_walking.bvh"]


def repetition(extra):
    print()
    print(f"3. Repetition: cycles whose primitive string equals the previous cycle's (segment --episodes {' '.join(extra)})")
    print(f"{'take':38} {'cycles':>6} {'period s':>8} {'body':16} {'segs/cyc':>8} {'same':>5} {'shuffled':>8} {'cyclic':>6}")
    rng = random.Random(1)
    all_same, all_shuf, all_cyc = [], [], []
    for name in WALKS:
        path = os.path.join(DATA, "bvh", name)
        bounds, rate = gait_cycles(path)
        if bounds is None:
            print(f"{name:38} {'-':>6}  fewer than three gait cycles found: not measured")
            continue
        doc = run_json(["segment", path, "--episodes", "--json"] + extra + feasible_bodies(path))
        period = float(np.mean(np.diff(bounds))) / rate
        for b in doc["bodies"]:
            if not LEG.search(b["name"].split(":")[-1]) or len(b["segments"]) < 2:
                continue
            syms = [s["symbol"] for s in b["segments"]]
            strings = strings_per_cycle(b["segments"], syms, bounds)
            same = repeat_fraction(strings)
            shuf = []
            for _ in range(200):
                s2 = syms[:]
                rng.shuffle(s2)
                shuf.append(repeat_fraction(strings_per_cycle(b["segments"], s2, bounds)))
            cyc = cyclic_fraction(strings)
            all_cyc.append(cyc)
            all_same.append(same)
            all_shuf.append(float(np.mean(shuf)))
            segs = float(np.mean([len(s) for s in strings]))
            print(f"{name:38} {len(bounds) - 1:6} {period:8.2f} {b['name']:16} {segs:8.1f} {same:5.2f} "
                  f"{np.mean(shuf):8.2f} {cyc:6.2f}")
    s = float(np.mean(all_same)) if all_same else 0.0
    r = float(np.mean(all_shuf)) if all_shuf else 0.0
    c = float(np.mean(all_cyc)) if all_cyc else 0.0
    print(f"{'overall (mean over leg bodies)':38} {'':6} {'':8} {'':16} {'':8} {s:5.2f} {r:8.2f} {c:6.2f}")
    print("   same: identical to the previous cycle's string; shuffled: the same with the body's symbols")
    print("   shuffled among its segments (200 draws); cyclic: identical up to rotation")
    return s, r, c


def periodic_peaks(x, rate, lo_s, hi_s):
    """Peaks of a smoothed signal, one per period (the autocorrelation's highest peak between lo_s and
    hi_s seconds), at least 0.7 periods apart; None with fewer than four."""
    x = smooth(x - x.mean(), max(1, int(0.05 * rate)))
    n = len(x)
    lo, hi = int(lo_s * rate), min(int(hi_s * rate), n // 2)
    if hi <= lo:
        return None
    ac = np.array([np.dot(x[:-lag], x[lag:]) / (n - lag) for lag in range(lo, hi)])
    period = lo + int(np.argmax(ac))
    peaks = []
    for i in np.argsort(-x):
        if all(abs(i - p) >= 0.7 * period for p in peaks):
            peaks.append(int(i))
    peaks = sorted(p for p in peaks if 0 < p < n - 1)
    return peaks if len(peaks) >= 4 else None


def mirror(name):
    for a, b in (("Left", "Right"), ("Right", "Left")):
        if name.startswith(a):
            return b + name[len(a):]
    return None


def repetition_held_out(extra):
    """Repeated exercise cycles on the two Fox-labelled CMU takes (not used to choose the stroke rule):
    in every labelled stretch longer than 4 s, the rotation channel that varies most (of a joint that is
    a body) gives the cycles (periodic_peaks, 0.4-3 s); that joint's body and its mirror are scored."""
    import measure_activities as ma

    print()
    print(f"3b. Repetition held out: exercise cycles in the labelled stretches of the Fox takes (segment --episodes {' '.join(extra)})")
    print(f"{'take':8} {'stretch s':>12} {'cycles':>6} {'body':16} {'same':>5} {'shuffled':>8}")
    rng = random.Random(1)
    same_all, shuf_all = [], []
    for name, trial, _ in ma.FOX:
        path = os.path.join(DATA, "bvh", name)
        _, ft, rows, ch = read_bvh(path)
        rate = 1.0 / ft
        doc = run_json(["segment", path, "--episodes", "--json"] + extra + feasible_bodies(path))
        bodies = {b["name"]: b for b in doc["bodies"] if len(b["segments"]) >= 2}
        data = np.array([[float(v) for v in r] for r in rows if len(r) == len(ch)])
        bounds = [0] + ma.true_boundaries(trial) + [len(data)]
        for a, b in zip(bounds, bounds[1:]):
            if (b - a) / rate < 4.0:
                continue
            cols = [i for i, (j, c) in enumerate(ch) if j in bodies and c.lower().endswith("rotation")]
            seg = np.unwrap(np.radians(data[a:b, cols]), axis=0)
            k = int(np.argmax(seg.std(axis=0)))
            joint = ch[cols[k]][0]
            peaks = periodic_peaks(seg[:, k], rate, 0.4, 3.0)
            if peaks is None:
                print(f"{trial:8} {a / rate:5.1f}-{b / rate:5.1f}      -  no periodic channel")
                continue
            cyc = [a + p for p in peaks]
            for bn in [joint, mirror(joint)]:
                if bn not in bodies:
                    continue
                body = bodies[bn]
                syms = [g["symbol"] for g in body["segments"]]
                same = repeat_fraction(strings_per_cycle(body["segments"], syms, cyc))
                shuf = []
                for _ in range(100):
                    s2 = syms[:]
                    rng.shuffle(s2)
                    shuf.append(repeat_fraction(strings_per_cycle(body["segments"], s2, cyc)))
                same_all.append(same)
                shuf_all.append(float(np.mean(shuf)))
                print(f"{trial:8} {a / rate:5.1f}-{b / rate:5.1f} {len(cyc) - 1:6} {bn:16} {same:5.2f} {np.mean(shuf):8.2f}")
    s_ = float(np.mean(same_all)) if same_all else 0.0
    r_ = float(np.mean(shuf_all)) if shuf_all else 0.0
    print(f"{'overall':8} {'':12} {'':6} {'':16} {s_:5.2f} {r_:8.2f}")
    return s_, r_


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--extra-args", default="", help="extra arguments for the --episodes runs (parts 2, 3)")
    args = ap.parse_args()
    ensure_binary()
    extra = args.extra_args.split()
    with tempfile.TemporaryDirectory() as tmp:
        g, ge, gr = gait_events(tmp)
        gd, gdr = gait_events_default(extra)
        gc = gait_contacts(extra)
        p, r, f, same, total = known_cuts(tmp, extra)
        ep_share, ep_multi, ep_total = episodes_repeat(extra)
        rs, rr, rc = repetition(extra)
        hs, hr = repetition_held_out(extra)
        import measure_activities  # parts 4 and 5: activities against people and known cuts

        act_fig, act_cuts, act_chains = measure_activities.run(tmp, extra)
        import measure_library  # part 7: repeated cycles across a library: the same motion?

        lib_same, lib_close, lib_close2 = measure_library.repetition(tmp)
    print()
    print(f"summary: gait events hit {g:.2f} (even {ge:.2f}, random {gr:.2f}), with default bodies and solver "
          f"{gd:.2f} (chance {gdr:.2f}, x{gd / max(gdr, 1e-9):.1f}); known cuts whole-body "
          f"P {p:.2f} R {r:.2f} F {f:.2f}, repeats same ids {same}/{total}; whole-body episodes in a repeated id "
          f"{ep_share:.2f} ({ep_multi} of {ep_total} takes over 10 s with more than one); "
          f"repeated cycles {rs:.2f} (shuffled {rr:.2f}, cyclic {rc:.2f}); held out, exercise cycles {hs:.2f} "
          f"(shuffled {hr:.2f})")
    print("summary: gait events at the ends of the foot bodies' contacts (defaults): " + "; ".join(
        f"{k} {h:.2f} (chance {c:.2f}, x{h / max(c, 1e-9):.1f}, {n} events)" for k, (h, c, n) in gc.items()))
    print("summary: " + measure_activities.summary(act_fig, act_cuts, act_chains))
    print(f"summary: repeated cycles in a library of six takes: the same motion {lib_same:.2f}; within the "
          f"motion distance of the next cycle {lib_close:.2f}, of the next but one {lib_close2:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
