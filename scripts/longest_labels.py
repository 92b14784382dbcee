"""The longest label at every level over the real corpus, as a user gets them.

Runs `mocapseg segment FILE --episodes --json` (the CLI's defaults) on every capture in ../shared/data/bvh
and ../shared/data/c3d, collects every label (primitive, whole-body interval, body episode, whole-body
episode, activity) and prints, per level, how many there are and the longest with its file; then the
longest of all. Takes the analysis refuses (no bodies, every sample invalid) are listed, not counted.
Exit status 1 if any label is longer than 64 characters.

  usage: python3 scripts/longest_labels.py [--bin target/release/mocapseg] [--data ../shared/data]
"""

import argparse
import glob
import json
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
LIMIT = 64


def labels(doc):
    for body in doc.get("bodies", []):
        for s in body.get("segments", []):
            if s.get("label") is not None:
                yield "primitive", s["label"]
        for e in body.get("episodes", []):
            yield "body episode", e["label"]
    whole = doc.get("whole_body") or {}
    for label in (whole.get("labels") or {}).values():
        yield "whole-body interval", label
    for e in whole.get("episodes", []):
        yield "whole-body episode", e["label"]
    for a in whole.get("activities", []):
        yield "activity", a["label"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default=os.path.join(HERE, "..", "target", "release", "mocapseg"))
    ap.add_argument("--data", default=os.path.join(HERE, "..", "..", "shared", "data"))
    args = ap.parse_args()
    files = sorted(glob.glob(os.path.join(args.data, "bvh", "*.bvh")) + glob.glob(os.path.join(args.data, "c3d", "*.c3d")))
    best = {}
    counts = {}
    failed = []
    for f in files:
        out = subprocess.run([args.bin, "segment", f, "--episodes", "--json"], capture_output=True, text=True)
        if out.returncode != 0:
            failed.append("%s: %s" % (os.path.basename(f), out.stderr.strip().splitlines()[-1:] or "failed"))
            continue
        for level, label in labels(json.loads(out.stdout)):
            counts[level] = counts.get(level, 0) + 1
            if level not in best or len(label) > len(best[level][0]):
                best[level] = (label, os.path.basename(f))
    for level in ("primitive", "whole-body interval", "body episode", "whole-body episode", "activity"):
        if level in best:
            label, f = best[level]
            print("%-20s %6d labels, longest %2d chars: %r (%s)" % (level, counts[level], len(label), label, f))
        else:
            print("%-20s      0 labels" % level)
    for line in failed:
        print("not analysed: %s" % line)
    top = max(best.values(), key=lambda b: len(b[0])) if best else ("", "")
    print("longest_labels: %d takes, %d not analysed, longest label %d characters (%s): %r"
          % (len(files), len(failed), len(top[0]), top[1], top[0]))
    return 0 if len(top[0]) <= LIMIT else 1


if __name__ == "__main__":
    sys.exit(main())
