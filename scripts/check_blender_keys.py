"""Sparse keys survive Blender: a `--key-error D` GLB imported in real Blender (bpy) through the installed
mocapseg extension keeps its keys and its bound.

    .venv-blender/bin/python scripts/check_blender_keys.py --extension ZIP --bound D DENSE.glb SPARSE.glb [...]

For each pair (the key-per-frame export of a take and its `--key-error D` export), both are imported
through the extension's operator (bpy.ops.import_scene.mocapseg_gltf, installed from ZIP into a throw-away
user directory, as scripts/test_blender.py does), then:
  - keys: every F-curve of the sparse file's take Action (a bone's location, rotation_quaternion or scale
    component, or a marker object's) has exactly as many keyframes as the glTF channel it came from has
    keys (the sampler's input count, read from the GLB itself); no channel is left without its F-curves;
  - bound: at every frame of the take, every bone's head (armature.matrix_world @ pose_bone.head) and every
    other animated object's world position in the sparse import lies within D (plus 2e-5 m for Blender's
    float32 posing) of the dense import's.
Blender interpolates a quaternion F-curve component by component (then normalises), not by slerp as glTF
readers do, so the bound read here is Blender's own. Prints one line per file and a summary; exit 0 when
every check passed, 1 otherwise.
"""

import argparse
import json
import os
import struct
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
# test_blender reads --extension ZIP from sys.argv when imported: it then makes the throw-away Blender user
# directory before bpy is imported, and gives the installer and the operator's import.
import test_blender as tb  # noqa: E402
import bpy  # noqa: E402

FLOAT_SLACK = 2e-5
PATHS = {"translation": "location", "rotation": "rotation_quaternion", "scale": "scale"}


def glb_channels(path):
    """{(node name, blender property): key count} of the first animation, read from the GLB's JSON."""
    with open(path, "rb") as fh:
        data = fh.read()
    n = struct.unpack("<I", data[12:16])[0]
    doc = json.loads(data[20:20 + n])
    anim = doc["animations"][0]
    out = {}
    for ch in anim["channels"]:
        node = doc["nodes"][ch["target"]["node"]].get("name", "")
        path = ch["target"]["path"]
        if path not in PATHS:
            continue
        count = doc["accessors"][anim["samplers"][ch["sampler"]]["input"]]["count"]
        out[(node, PATHS[path])] = count
    return out


def take_fcurves(result):
    """{(owner name, property): [keyframe counts per component]} of the take's Actions (the first glTF
    animation's) on the imported armatures and objects."""
    out = {}
    take = result["actions"][0] if result["actions"] else None
    for name in result["objects"]:
        obj = bpy.data.objects[name]
        ad = obj.animation_data
        if ad is None or ad.action is None or take is None or tb.SUFFIX.sub("", ad.action.name) != tb.cut(take):
            continue
        # the F-curves of this object's slot (the marker objects share one Action, a slot each)
        bags = [strip.channelbag(ad.action_slot) for layer in ad.action.layers for strip in layer.strips]
        for fc in (fc for bag in bags if bag is not None for fc in bag.fcurves):
            dp = fc.data_path
            if dp.startswith('pose.bones["'):
                owner = dp[len('pose.bones["'):dp.index('"]')]
                prop = dp[dp.index('"].') + 3:]
            else:
                owner, prop = name, dp
            out.setdefault((owner, prop), []).append(len(fc.keyframe_points))
    return out


def positions(result, frames):
    """[frame] -> {name: (x, y, z)} of every bone head and every imported object, in glTF's frame."""
    scene = bpy.context.scene
    arms = [bpy.data.objects[n] for n in result["armatures"]]
    others = [bpy.data.objects[n] for n in result["objects"] if bpy.data.objects[n].type != "ARMATURE"]
    out = []
    for f in frames:
        scene.frame_set(f)
        here = {}
        for arm in arms:
            for pb in arm.pose.bones:
                here[pb.name] = tb.to_gltf(arm.matrix_world @ pb.head)
        for obj in others:
            here[obj.name] = tb.to_gltf(obj.matrix_world.translation)
        out.append(here)
    return out


def check_pair(dense, sparse, bound, c):
    tb.reset_scene()
    rd = tb.import_file(dense)
    frames = list(range(bpy.context.scene.frame_start, bpy.context.scene.frame_end + 1))
    want = positions(rd, frames)
    tb.reset_scene()
    rs = tb.import_file(sparse)
    got = positions(rs, frames)
    tag = os.path.basename(sparse)
    # keys
    channels = glb_channels(sparse)
    curves = take_fcurves(rs)
    matched = 0
    for (node, prop), count in channels.items():
        counts = curves.get((node, prop))
        if not c.check(counts is not None, "%s: no F-curves for %s %s (%d keys in the file)" % (tag, node, prop, count)):
            continue
        matched += 1
        c.check(all(k == count for k in counts),
                "%s: %s %s has %s keyframes, the glTF channel %d keys" % (tag, node, prop, counts, count))
    file_keys = sum(channels.values())
    blender_keys = sum(sum(v) for k, v in curves.items() if k in channels)
    # bound
    worst = 0.0
    where = None
    for f, (w, g) in enumerate(zip(want, got)):
        c.check(set(w) == set(g), "%s: frame %d: the sparse import has other bones or objects" % (tag, frames[f]))
        for name, p in w.items():
            q = g.get(name)
            if q is None:
                continue
            d = sum((a - b) ** 2 for a, b in zip(p, q)) ** 0.5
            if d > worst:
                worst, where = d, (name, frames[f])
    c.check(worst <= bound + FLOAT_SLACK,
            "%s: %s at frame %s is %.6g m from the dense import's, over %g m" % (tag, where and where[0],
                                                                                 where and where[1], worst, bound))
    c.max_err = max(c.max_err, worst)
    print("%s: %d channels (%d keys in the file, %d keyframes in Blender on %d F-curves), %d frames, "
          "worst %.4f mm (bound %g mm)"
          % (tag, len(channels), file_keys, blender_keys, sum(len(v) for v in curves.values()), len(frames),
             worst * 1e3, bound * 1e3))
    return worst


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pairs", nargs="+", help="DENSE.glb SPARSE.glb ...")
    ap.add_argument("--extension", metavar="ZIP", required=True)
    ap.add_argument("--bound", type=float, required=True, help="metres")
    args = ap.parse_args()
    if len(args.pairs) % 2:
        ap.error("arguments must be DENSE.glb SPARSE.glb pairs")
    c = tb.Checker(quiet=True)
    tb.mocapseg_import = tb.install_extension(args.extension, c)
    if tb.mocapseg_import is None:
        print("check_blender_keys: FAILED: the extension did not install")
        return 1
    for dense, sparse in zip(args.pairs[0::2], args.pairs[1::2]):
        try:
            check_pair(dense, sparse, args.bound, c)
        except Exception as e:  # a failed import is a failed check with its message
            c.check(False, "%s: %s" % (sparse, e))
    status = "OK" if not c.failures else "FAILED (%d)" % len(c.failures)
    print("check_blender_keys: %s: %d files, %d checks, worst %.4f mm (bound %g mm; Blender %s)"
          % (status, len(args.pairs) // 2, c.checks, c.max_err * 1e3, args.bound * 1e3, bpy.app.version_string))
    return 0 if not c.failures else 1


if __name__ == "__main__":
    sys.exit(main())
