#!/usr/bin/env python3
"""Sparse keys, measured from the files alone: the keys, the bytes and the worst world-position error of
a sparse glTF/GLB against the key-per-frame export of the same take.

    measure_keys.py DENSE.glb SPARSE.glb [SPARSE2.glb ...] [--json]

Its own sampler, independent of mocapseg's code: pygltflib reads both files, every channel is sampled at
every key time of the dense file (the source frames) as the glTF 2.0 spec interpolates it (LINEAR: lerp,
slerp with the spec's shortest path; STEP; CUBICSPLINE: the spec's Hermite form), nodes are posed by their
TRS and placed by forward kinematics from the scene's roots, and every node of the dense file is compared
with the node of the same name in the sparse one (names repeat rarely; a repeat is matched in order).
Keys are the sum of the animation samplers' input counts of the first animation; bytes the file size
(.gltf: with its buffers).
"""

import json
import os
import sys

import numpy as np
import pygltflib

COMPONENTS = {5126: np.float32, 5123: np.uint16, 5121: np.uint8, 5122: np.int16, 5120: np.int8, 5125: np.uint32}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
NORMALISE = {np.uint16: 65535.0, np.uint8: 255.0, np.int16: 32767.0, np.int8: 127.0}


def load(path):
    g = pygltflib.GLTF2().load(path)
    blobs = []
    for b in g.buffers:
        if b.uri is None:
            blobs.append(g.binary_blob())
        elif b.uri.startswith("data:"):
            blobs.append(g.decode_data_uri(b.uri))
        else:
            from urllib.parse import unquote

            with open(os.path.join(os.path.dirname(path), unquote(b.uri)), "rb") as f:
                blobs.append(f.read())
    return g, blobs


def accessor(g, blobs, index):
    a = g.accessors[index]
    v = g.bufferViews[a.bufferView]
    dtype = COMPONENTS[a.componentType]
    width = WIDTH[a.type]
    item = np.dtype(dtype).itemsize * width
    stride = v.byteStride or item
    start = (v.byteOffset or 0) + (a.byteOffset or 0)
    raw = np.frombuffer(blobs[v.buffer], dtype=np.uint8, count=stride * (a.count - 1) + item, offset=start)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(a.count, item), strides=(stride, 1))
    out = np.ascontiguousarray(rows).view(dtype).reshape(a.count, width).astype(np.float64)
    if a.normalized and dtype in NORMALISE:
        out = np.maximum(out / NORMALISE[dtype], -1.0)
    return out


def slerp(a, b, u):
    """The spec's slerp, rows of [x, y, z, w], shortest path."""
    d = np.sum(a * b, axis=1)
    s = np.where(d < 0, -1.0, 1.0)
    d = np.clip(np.abs(d), -1.0, 1.0)
    th = np.arccos(d)
    sn = np.sin(th)
    small = sn < 1e-9
    sn = np.where(small, 1.0, sn)
    wa = np.where(small, 1.0 - u, np.sin((1.0 - u) * th) / sn)
    wb = np.where(small, u, np.sin(u * th) / sn) * s
    q = wa[:, None] * a + wb[:, None] * b
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def sample(times, values, interpolation, path, t):
    """The channel at times `t` (rows)."""
    n = len(times)
    cubic = interpolation == "CUBICSPLINE"
    if cubic:
        values = values.reshape(n, 3, -1)
    k = np.clip(np.searchsorted(times, t, side="right") - 1, 0, n - 1)
    k1 = np.minimum(k + 1, n - 1)
    span = times[k1] - times[k]
    u = np.where(span > 0, (t - times[k]) / np.where(span > 0, span, 1.0), 0.0)
    u = np.clip(u, 0.0, 1.0)
    if cubic:
        vk, vk1 = values[k, 1], values[k1, 1]
        bk, ak1 = values[k, 2], values[k1, 0]  # out-tangent of k, in-tangent of k+1
        td = span[:, None]
        u2, u3 = u * u, u * u * u
        h = [2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, -2 * u3 + 3 * u2, u3 - u2]
        out = h[0][:, None] * vk + td * h[1][:, None] * bk + h[2][:, None] * vk1 + td * h[3][:, None] * ak1
        if path == "rotation":
            out = out / np.linalg.norm(out, axis=1, keepdims=True)
        return out
    if interpolation == "STEP":
        return values[k]
    if path == "rotation":
        return slerp(values[k], values[k1], u)
    return values[k] + u[:, None] * (values[k1] - values[k])


def quat_matrix(q):
    x, y, z, w = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    m = np.empty((len(q), 3, 3))
    m[:, 0, 0] = 1 - 2 * (y * y + z * z)
    m[:, 0, 1] = 2 * (x * y - z * w)
    m[:, 0, 2] = 2 * (x * z + y * w)
    m[:, 1, 0] = 2 * (x * y + z * w)
    m[:, 1, 1] = 1 - 2 * (x * x + z * z)
    m[:, 1, 2] = 2 * (y * z - x * w)
    m[:, 2, 0] = 2 * (x * z - y * w)
    m[:, 2, 1] = 2 * (y * z + x * w)
    m[:, 2, 2] = 1 - 2 * (x * x + y * y)
    return m


def world_positions(path, t=None):
    """({name: [frames, 3] world origins}, sample times, keys, bytes)."""
    g, blobs = load(path)
    anim = g.animations[0] if g.animations else None
    channels = {}
    keys = 0
    if anim is not None:
        for c in anim.channels:
            s = anim.samplers[c.sampler]
            times = accessor(g, blobs, s.input)[:, 0]
            keys += len(times)
            channels[(c.target.node, c.target.path)] = (times, accessor(g, blobs, s.output), s.interpolation or "LINEAR")
    if t is None:
        t = np.unique(np.concatenate([v[0] for v in channels.values()])) if channels else np.zeros(1)
    frames = len(t)
    local = []
    for i, node in enumerate(g.nodes):
        if node.matrix is not None and node.matrix != [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]:
            m = np.array(node.matrix, dtype=np.float64).reshape(4, 4).T
            local.append(np.broadcast_to(m, (frames, 4, 4)).copy())
            continue
        tr = np.tile(np.array(node.translation or [0, 0, 0], dtype=np.float64), (frames, 1))
        ro = np.tile(np.array(node.rotation or [0, 0, 0, 1], dtype=np.float64), (frames, 1))
        sc = np.tile(np.array(node.scale or [1, 1, 1], dtype=np.float64), (frames, 1))
        for prop in ("translation", "rotation", "scale"):
            if (i, prop) in channels:
                times, values, interp = channels[(i, prop)]
                v = sample(times, values, interp, prop, t)
                if prop == "translation":
                    tr = v
                elif prop == "rotation":
                    ro = v / np.linalg.norm(v, axis=1, keepdims=True)
                else:
                    sc = v
        m = np.zeros((frames, 4, 4))
        m[:, :3, :3] = quat_matrix(ro) * sc[:, None, :]
        m[:, :3, 3] = tr
        m[:, 3, 3] = 1
        local.append(m)
    world = [None] * len(g.nodes)
    parent = {}
    for i, node in enumerate(g.nodes):
        for c in node.children or []:
            parent[c] = i

    def place(i):
        if world[i] is None:
            p = parent.get(i)
            world[i] = local[i] if p is None else np.matmul(place(p), local[i])
        return world[i]

    out = {}
    seen = {}
    for i, node in enumerate(g.nodes):
        name = node.name or f"#{i}"
        n = seen.get(name, 0)
        seen[name] = n + 1
        out[name if n == 0 else f"{name}#{n}"] = place(i)[:, :3, 3]
    size = os.path.getsize(path)
    for b in g.buffers:
        if b.uri and not b.uri.startswith("data:"):
            from urllib.parse import unquote

            size += os.path.getsize(os.path.join(os.path.dirname(path), unquote(b.uri)))
    return out, t, keys, size


def measure(dense_path, sparse_paths):
    dense, t, dense_keys, dense_bytes = world_positions(dense_path)
    rows = [{"file": dense_path, "keys": dense_keys, "bytes": dense_bytes, "worst_m": 0.0}]
    for p in sparse_paths:
        sparse, _, keys, size = world_positions(p, t)
        worst, missing = 0.0, 0
        for name, pos in dense.items():
            if name not in sparse:
                missing += 1
                continue
            worst = max(worst, float(np.max(np.linalg.norm(sparse[name] - pos, axis=1))))
        rows.append({"file": p, "keys": keys, "bytes": size, "worst_m": worst, "missing_nodes": missing})
    return rows


def main(argv):
    as_json = "--json" in argv
    args = [a for a in argv if a != "--json"]
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    rows = measure(args[0], args[1:])
    if as_json:
        print(json.dumps(rows))
    else:
        for r in rows:
            print(f"{r['keys']:>9} keys {r['bytes']:>10} bytes  worst {r['worst_m'] * 1000:.4f} mm  {r['file']}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
