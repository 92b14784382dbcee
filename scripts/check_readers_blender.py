#!/usr/bin/env python3
"""Our FBX and glTF readers against real Blender (bpy 5.0.1, .venv-blender): joint world positions per frame.

Usage: .venv-blender/bin/python scripts/check_readers_blender.py --bin target/release/examples/bvh_positions
           [--fbx FILE ...] [--bvh-to-glb FILE.bvh ...] [--tolerance M]

- FBX: Blender's FBX importer (bpy.ops.import_scene.fbx, defaults) reads the file; for every animation stack
  Blender made an action for (named "<armature>|<stack>" or "<stack>"), that action is put on the armature
  and, at every frame of our take (time t0 + f / rate, set in Blender as frame t * scene fps with its
  subframe), every pose bone's head in world space (Blender: metres, Z up) is compared with our joint of
  the same name (`bvh_positions FILE --take STACK`: metres, Y up, converted as (x, y, z) -> (x, -z, y)).
- glTF written by Blender: the BVH is imported (bpy.ops.import_anim.bvh, scaled to metres by our reader's
  unit for it), exported as GLB by Blender's glTF exporter, and that GLB read by our reader; its joints are
  compared with our BVH reader's forward kinematics of the source, frame by frame (Blender keys one
  frame per BVH frame), in glTF's Y-up metres.
Prints one line per take and a summary line "readers vs Blender: N takes in F files, worst difference E m";
exits 1 if any take is worse than --tolerance (default 1e-4 m) or has no joint in common, 2 on usage.
Blender imports binary FBX 7100+ only; an ASCII or 6.1 file is listed as skipped (ufbx alone reads it).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile

import bpy
from mathutils import Vector


def ours(binary, path, take=None, unit=None):
    cmd = [binary, path] + ([unit] if unit else []) + (["--take", take] if take is not None else [])
    out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
    d = json.loads(out)
    k = d["metres_per_unit"]
    pos = [[(row[3 * j] * k, row[3 * j + 1] * k, row[3 * j + 2] * k) for j in range(len(d["joints"]))] for row in d["positions"]]
    return d, pos


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)


def armatures():
    return [o for o in bpy.context.scene.objects if o.type == "ARMATURE"]


def check_fbx(binary, path, tol):
    reset()
    try:
        bpy.ops.import_scene.fbx(filepath=path)
    except RuntimeError as e:  # Blender reads binary FBX 7100+ only: such a file has no independent reading here
        return [(os.path.basename(path), None, 0, None, f"skipped: Blender cannot import it ({str(e).splitlines()[0]})")]
    scene = bpy.context.scene
    fps = scene.render.fps / scene.render.fps_base
    arms = armatures()
    if not arms:
        return [(os.path.basename(path), None, 0, float("inf"), "Blender made no armature")]
    results = []
    actions = list(bpy.data.actions)
    for action in actions:
        arm = next((a for a in arms if action.name.startswith(a.name + "|")), arms[0])
        # "<armature>|<stack>" (Blender's export) or "<armature>|<stack>|<layer>" (Blender 5's import): the
        # stack is what follows the armature's name, without a layer suffix
        parts = action.name.split("|")
        candidates = ["|".join(parts[i:j]) for i in range(len(parts)) for j in range(len(parts), i, -1)]
        d = pos = None
        for stack in candidates:
            try:
                d, pos = ours(binary, path, take=stack)
                break
            except subprocess.CalledProcessError:
                continue
        if d is None:
            results.append((os.path.basename(path), action.name, 0, float("inf"), "our reader has no such take"))
            continue
        if arm.animation_data is None:
            arm.animation_data_create()
        arm.animation_data.action = action
        if hasattr(arm.animation_data, "action_suitable_slots") and arm.animation_data.action_suitable_slots:
            arm.animation_data.action_slot = arm.animation_data.action_suitable_slots[0]
        names = d["joints"]
        common = [(j, n) for j, n in enumerate(names) if n in arm.pose.bones]
        if not common:
            results.append((os.path.basename(path), stack, 0, float("inf"), "no joint in common"))
            continue
        rate = d["frame_rate"]
        start = action.frame_range[0] / fps
        worst = 0.0
        for f in range(d["frames"]):
            t = start + f / rate
            frame = t * fps
            whole = int(frame // 1)
            scene.frame_set(whole, subframe=frame - whole)
            for j, n in common:
                head = arm.matrix_world @ arm.pose.bones[n].head
                x, y, z = pos[f][j]
                worst = max(worst, (head - Vector((x, -z, y))).length)
        results.append((os.path.basename(path), stack, d["frames"], worst, f"{len(common)} of {len(names)} joints"))
    return results


def check_blender_glb(binary, bvh, tol, tmp):
    src, src_pos = ours(binary, bvh)
    reset()
    bpy.ops.import_anim.bvh(filepath=bvh, global_scale=src["metres_per_unit"])
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, src["frames"]
    glb = os.path.join(tmp, os.path.splitext(os.path.basename(bvh))[0] + ".blender.glb")
    bpy.ops.export_scene.gltf(filepath=glb, export_format="GLB", export_animations=True)
    d, pos = ours(binary, glb)
    index = {n: j for j, n in enumerate(src["joints"])}
    common = [(j, index[n]) for j, n in enumerate(d["joints"]) if n in index]
    worst = 0.0
    for f in range(min(d["frames"], src["frames"])):
        for j, k in common:
            a, b = pos[f][j], src_pos[f][k]
            worst = max(worst, sum((p - q) ** 2 for p, q in zip(a, b)) ** 0.5)
    note = f"{len(common)} of {len(src['joints'])} joints, {d['frames']} of {src['frames']} frames"
    if d["frames"] != src["frames"] or not common:
        worst = float("inf")
    return [(os.path.basename(glb), "(Blender's glTF export)", d["frames"], worst, note)]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--fbx", nargs="*", default=[])
    ap.add_argument("--bvh-to-glb", nargs="*", default=[])
    ap.add_argument("--tolerance", type=float, default=1e-4)
    a = ap.parse_args(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else sys.argv[1:])
    if not a.fbx and not a.bvh_to_glb:
        ap.error("nothing to check")
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        for f in a.fbx:
            results += check_fbx(a.bin, f, a.tolerance)
        for b in a.bvh_to_glb:
            results += check_blender_glb(a.bin, b, a.tolerance, tmp)
    failed = 0
    for file, take, frames, worst, note in results:
        if worst is None:
            print(f"{file}: {note}")
            continue
        bad = not worst <= a.tolerance
        failed += bad
        print(f"{file} [{take}]: {frames} frames, worst {worst:.3g} m ({note}){' FAILED' if bad else ''}")
    compared = [r for r in results if r[3] is not None]
    files = len({r[0] for r in compared})
    worst = max((r[3] for r in compared), default=0.0)
    print(f"readers vs Blender: {len(compared)} takes in {files} files, worst difference {worst:.3g} m"
          + (f"; {failed} FAILED" if failed else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
