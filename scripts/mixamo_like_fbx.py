#!/usr/bin/env python3
"""A Mixamo-like FBX scene for tests/fbx_read.rs: two animation stacks, the first holding still.

    python3 scripts/mixamo_like_fbx.py IN.fbx OUT_PREFIX

Mixamo's downloads hold two animation stacks, `Take 001` (the character holding still) before
`mixamo.com` (the motion), on bones named `mixamorig:<Bone>`. No Mixamo file may be copied into the
repository (MANIFEST.tsv), and none is stored as text where it could be found, so this builds the same
layout from a real binary FBX whose first stack holds still: Blender 2.79's
`ufbx_blender_279_sausage_7400_binary.fbx` (stacks `Skeleton|Base`, whose 36 curves hold one value each,
then `Skeleton|Spin`, `Skeleton|Wiggle`). It keeps its 4 joints and first two stacks with every key
(scripts/small_fbx.py's cut), renames the stacks `Take 001` and `mixamo.com` (their `Takes` entries too)
and the models `mixamorig:<name>`, and writes OUT_PREFIX-bin-7400.fbx, binary as Mixamo's files are and
as Blender imports (scripts/check_readers_blender.py --fbx; Blender reads no ASCII FBX).

    python3 scripts/mixamo_like_fbx.py ../shared/data/fbx/ufbx_blender_279_sausage_7400_binary.fbx \\
        tests/producers/fbx/mixamo-like
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import small_fbx  # noqa: E402

STACKS = {b"Skeleton|Base": b"Take 001", b"Skeleton|Spin": b"mixamo.com"}


def rename(value):
    """A name property: `Name\\0\\1Class` in binary (the class after), or plain."""
    name, sep, cls = value.partition(b"\x00\x01")
    if name in STACKS:
        return STACKS[name] + sep + cls
    if cls == b"Model" and not name.startswith(b"mixamorig:"):
        return b"mixamorig:" + name + sep + cls
    return value


def walk(node, in_takes=False):
    name, props, children = node
    if name in ("AnimationStack", "Model") and len(props) > 1 and props[1][0] == "S":
        props = [props[0], ("S", rename(props[1][1]))] + props[2:]
    if in_takes and name in ("Take", "Current") and props and props[0][0] == "S":
        props = [("S", STACKS.get(props[0][1], props[0][1]))] + props[1:]
    return (name, props, [walk(c, in_takes or name == "Takes") for c in children])


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with open(sys.argv[1], "rb") as f:
        version, top = small_fbx.parse(f.read())
    small = small_fbx.cut(version, top, joints=4, keys=1000, stacks=2, curve_nodes_max=1000)
    small = [walk(n) for n in small]
    path = f"{sys.argv[2]}-bin-{version}.fbx"
    data = small_fbx.write_binary(version, small, False)
    with open(path, "wb") as f:
        f.write(data)
    print(f"{path}: {len(data)} bytes")


if __name__ == "__main__":
    main()
