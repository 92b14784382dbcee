#!/usr/bin/env python3
"""Dump a TRC file as read by trc-data-reader (an independent, published TRC reader) as JSON on stdout.

Usage: .venv/bin/python scripts/trc_oracle.py FILE

Prints {"header": {key: value}, "frames": [frame numbers], "times": [...], "rows": [[x1, y1, z1, x2, ...]]}
with null for what it read as missing. trc-data-reader splits rows on white space, so an empty cell does
not keep its column: in a row with empty cells it fills the first markers with the values present, in
order (tests/trc_real.rs compares those rows as the sequence of present values). It reads no marker when
the header says NumMarkers 0.
"""
import json
import math
import sys

from trc import TRCData

HEADER_KEYS = ["DataRate", "CameraRate", "NumFrames", "NumMarkers", "Units", "OrigDataRate",
               "OrigDataStartFrame", "OrigNumFrames"]


def main(path):
    data = TRCData()
    data.load(path)
    frames = data["Frame#"]
    rows = []
    for f in frames:
        _, line = data[f]
        rows.append([None if math.isnan(v) else v for xyz in line for v in xyz])
    out = {
        "header": {k: data[k] for k in HEADER_KEYS if k in data},
        "markers": data["Markers"],
        "frames": frames,
        "times": data["Time"],
        "rows": rows,
    }
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
