#!/usr/bin/env python3
"""Dump a C3D file's ROTATION data as read by ezc3d (an independent C3D reader) as JSON on stdout.

Usage: .venv/bin/python scripts/c3d_rotations_oracle.py FILE

Prints {"labels": [...], "rate": r, "frames": n, "matrices": [[m or null per segment] per frame]} where m is
the 4x4 matrix as 16 numbers row by row, and null marks a segment ezc3d reads as untracked (NaN).
"""
import json
import math
import sys

import ezc3d


def main(path):
    c = ezc3d.c3d(path)
    r = c["data"]["rotations"]  # (4, 4, segments, frames)
    group = c["parameters"]["ROTATION"]
    out = {
        "labels": list(group["LABELS"]["value"]),
        "rate": float(group["RATE"]["value"][0]),
        "frames": int(r.shape[3]),
        "matrices": [
            [None if any(math.isnan(v) for v in r[:, :, k, f].flat) else [float(v) for v in r[:, :, k, f].flat]
             for k in range(r.shape[2])]
            for f in range(r.shape[3])
        ],
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
