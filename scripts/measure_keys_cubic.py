#!/usr/bin/env python3
"""CUBICSPLINE against LINEAR, measured (not written): how many keys, and bytes of key data, a marker
take's translation channels would need as glTF CUBICSPLINE under the same per-marker bound as mocapseg's
LINEAR sparse keys.

    measure_keys_cubic.py DENSE.glb SPARSE.glb --bound D [--max-span N]

DENSE is the key-per-frame export of a marker take (C3D, TRC), SPARSE its `--key-error D` export. A marker
is a translation channel of its own node, held by mocapseg to D' = D (1 - 1e-3) at every frame (the whole
bound: no chain). For each animated channel of DENSE, the fewest CUBICSPLINE keys (at source frames) such
that the glTF spec's Hermite curve stays within D' of every frame: shortest path over edges (a, b), each
edge's in- and out-tangents (free per key in glTF) fitted by least squares to the frames between (so the
count is an upper bound on CUBICSPLINE's fewest: a minimax fit could need fewer); edges span at most
--max-span frames (default 120; also only an upper bound). LINEAR's keys are SPARSE's sampler inputs.
Bytes of key data: LINEAR 4 (time) + 12 per key; CUBICSPLINE 4 + 36 (in-tangent, value, out-tangent).
"""

import argparse
import json
import os
import struct
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import measure_keys as mk  # noqa: E402  (its pygltflib accessor reader)


def channels(path):
    """{node name: (times, values)} of the first animation's translation channels."""
    g, blobs = mk.load(path)
    anim = g.animations[0]
    out = {}
    for ch in anim.channels:
        if ch.target.path != "translation":
            continue
        s = anim.samplers[ch.sampler]
        out[g.nodes[ch.target.node].name] = (mk.accessor(g, blobs, s.input)[:, 0], mk.accessor(g, blobs, s.output))
    return out


def edge_error(t, p, a, b):
    """Worst distance, over frames strictly between a and b, of the Hermite curve with keys at a and b and
    least-squares tangents."""
    if b <= a + 1:
        return 0.0
    td = t[b] - t[a]
    u = (t[a + 1:b] - t[a]) / td
    h00, h10, h01, h11 = 2 * u**3 - 3 * u**2 + 1, u**3 - 2 * u**2 + u, -2 * u**3 + 3 * u**2, u**3 - u**2
    rest = p[a + 1:b] - h00[:, None] * p[a] - h01[:, None] * p[b]
    basis = np.stack([h10 * td, h11 * td], axis=1)
    coef, *_ = np.linalg.lstsq(basis, rest, rcond=None)
    return float(np.max(np.linalg.norm(rest - basis @ coef, axis=1)))


def fewest(t, p, bound, span):
    n = len(t)
    best = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    best[0] = 1
    for b in range(1, n):
        for a in range(max(0, b - span), b):
            if best[a] + 1 < best[b] and edge_error(t, p, a, b) <= bound:
                best[b] = best[a] + 1
    return int(best[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("dense")
    ap.add_argument("sparse")
    ap.add_argument("--bound", type=float, required=True)
    ap.add_argument("--max-span", type=int, default=120)
    a = ap.parse_args()
    d = a.bound * (1 - 1e-3)
    dense, sparse = channels(a.dense), channels(a.sparse)
    lin = cub = 0
    for name, (t, p) in dense.items():
        if name not in sparse or len(sparse[name][0]) <= 2 or not np.any(p != p[0]):
            continue
        lin += len(sparse[name][0])
        cub += fewest(t, p, d, a.max_span)
    print(json.dumps({
        "take": os.path.basename(a.dense), "bound": a.bound, "linear_keys": lin, "cubic_keys": cub,
        "linear_bytes": lin * 16, "cubic_bytes": cub * 40,
        "cubic_over_linear_keys": cub / max(1, lin), "cubic_over_linear_bytes": cub * 40 / max(1, lin * 16),
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
