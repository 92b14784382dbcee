#!/usr/bin/env python3
"""Small FBX files for the `fbx` fuzz target's seeds (fuzz/seeds/fbx/), cut from real binary FBX files.

    python3 scripts/small_fbx.py IN.fbx OUT_PREFIX [--joints N] [--keys K] [--stacks S] [--curve-nodes C]

A fuzz campaign caps its inputs (-max_len), and cuts every seed longer than that to a damaged prefix: at
4 KB, each real FBX file (60 KB and more) is refused at its first record, so that a campaign from those
seeds alone runs only the refusal path (cov 237 in 8 million executions). This keeps of IN's tree what
the reader reads, in 7 to 30 KB, small enough to be mutated whole at -max_len=32768: the header's
version records, GlobalSettings (axes, unit, time mode and span), the first N joint models (LimbNode,
Null, Root) with their node attributes and the bind pose's entries for them, the first S animation
stacks with their layers, the first C curve nodes of those joints' Lcl Translation, Rotation and
Scaling, and their curves cut to K keys; the property templates (Definitions) of the kinds kept, the
connections among what is kept, and the Takes. Meshes, skins, materials and the scene info are dropped.
The seeds in fuzz/seeds/fbx are (D=../shared/data/fbx):

    python3 scripts/small_fbx.py $D/ufbx_maya_game_sausage_7500_binary_wiggle.fbx fuzz/seeds/fbx/maya-2-joints --joints 2 --curve-nodes 2 --keys 3
    python3 scripts/small_fbx.py $D/ufbx_maya_game_sausage_7500_binary_wiggle.fbx fuzz/seeds/fbx/maya-4-joints --joints 4 --keys 4
    python3 scripts/small_fbx.py $D/ufbx_blender_279_sausage_7400_binary.fbx fuzz/seeds/fbx/blender-2-joints --joints 2 --stacks 2 --curve-nodes 2 --keys 3
    python3 scripts/small_fbx.py $D/ufbx_blender_279_sausage_7400_binary.fbx fuzz/seeds/fbx/blender-3-stacks --joints 3 --stacks 3 --curve-nodes 6 --keys 2
    python3 scripts/small_fbx.py $D/cmu_01_01_isaacgym_blender.fbx fuzz/seeds/fbx/cmu-4-joints --joints 4 --curve-nodes 4 --keys 3

It writes three files of the same scene: OUT_PREFIX-bin-VERSION.fbx in IN's binary layout (32-bit
record offsets before 7500, 64-bit from it), OUT_PREFIX-zip-VERSION.fbx the same with its arrays
deflated (array encoding 1, what the FBX SDK does for long arrays), and OUT_PREFIX-ascii.fbx in the
ASCII syntax. Only the standard library is used; the reader of the repository is not (the point is an
independent writer of the format). It prints each file's size; it fails if IN is not binary FBX.
"""

import argparse
import struct
import sys
import zlib

MAGIC = b"Kaydara FBX Binary  \x00\x1a\x00"
SCALARS = {"Y": "<h", "C": "<?", "I": "<i", "F": "<f", "D": "<d", "L": "<q"}
ARRAYS = {"f": "f", "d": "d", "l": "q", "i": "i", "b": "?"}


def parse(data):
    """(version, [node]) where a node is (name, [(type code, value)], [node])."""
    if not data.startswith(MAGIC):
        sys.exit("small_fbx: not a binary FBX file (no 'Kaydara FBX Binary' magic)")
    version = struct.unpack_from("<I", data, 23)[0]
    wide = version >= 7500

    def node(o):
        if wide:
            end, count, _ = struct.unpack_from("<QQQ", data, o)
            o += 24
        else:
            end, count, _ = struct.unpack_from("<III", data, o)
            o += 12
        name_len = data[o]
        o += 1
        if end == 0:
            return None, o
        name = data[o : o + name_len].decode("latin1")
        o += name_len
        props = []
        for _ in range(count):
            t = chr(data[o])
            o += 1
            if t in SCALARS:
                props.append((t, struct.unpack_from(SCALARS[t], data, o)[0]))
                o += struct.calcsize(SCALARS[t])
            elif t in ARRAYS:
                n, encoding, size = struct.unpack_from("<III", data, o)
                o += 12
                raw = data[o : o + size]
                o += size
                if encoding:
                    raw = zlib.decompress(raw)
                props.append((t, list(struct.unpack("<%d%s" % (n, ARRAYS[t]), raw))))
            elif t in "SR":
                n = struct.unpack_from("<I", data, o)[0]
                o += 4
                props.append((t, data[o : o + n]))
                o += n
            else:
                sys.exit(f"small_fbx: unknown property type {t!r} at byte {o - 1}")
        children = []
        while o < end:
            child, o = node(o)
            if child is None:
                break
            children.append(child)
        return (name, props, children), end

    o, top = 27, []
    while o < len(data):
        n, o = node(o)
        if n is None:
            break
        top.append(n)
    return version, top


def find(nodes, name):
    return [n for n in nodes if n[0] == name]


def child(n, name):
    found = find(n[2], name)
    return found[0] if found else None


# the properties of a joint's model that the reader's transforms depend on
MODEL_PROPERTIES = (b"Lcl Translation", b"Lcl Rotation", b"Lcl Scaling", b"PreRotation", b"PostRotation",
                    b"RotationOrder", b"RotationActive", b"InheritType", b"RotationOffset", b"RotationPivot",
                    b"ScalingOffset", b"ScalingPivot", b"GeometricTranslation", b"GeometricRotation",
                    b"GeometricScaling")


def cut(version, top, joints, keys, stacks, curve_nodes_max):
    """The reduced tree: see the module's documentation."""
    by_name = {n[0]: n for n in top}
    objects = by_name["Objects"][2]
    links = by_name["Connections"][2]
    models = [o for o in objects if o[0] == "Model" and o[1][2][1] in (b"LimbNode", b"Null", b"Root")]
    # joints: the first N models in a parent-first walk from the models no kept model parents
    parent = {l[1][1][1]: l[1][2][1] for l in links if l[1][0][1] == b"OO"}
    model_ids = {m[1][0][1] for m in models}
    kept, frontier = [], [m[1][0][1] for m in models if parent.get(m[1][0][1]) not in model_ids]
    while frontier and len(kept) < joints:
        i = frontier.pop(0)
        kept.append(i)
        frontier += [m[1][0][1] for m in models if parent.get(m[1][0][1]) == i]
    keep = set(kept)
    for o in objects:  # node attributes of kept models
        if o[0] == "NodeAttribute" and parent.get(o[1][0][1]) in keep:
            keep.add(o[1][0][1])
    anim_stacks = [o for o in objects if o[0] == "AnimationStack"][:stacks]
    keep |= {s[1][0][1] for s in anim_stacks}
    layers = {l[1][1][1] for l in links if l[1][0][1] == b"OO" and l[1][2][1] in keep
              and any(o[0] == "AnimationLayer" and o[1][0][1] == l[1][1][1] for o in objects)}
    keep |= layers
    transform = (b"Lcl Translation", b"Lcl Rotation", b"Lcl Scaling")
    curve_nodes = {l[1][1][1] for l in links if l[1][0][1] == b"OP" and l[1][2][1] in set(kept)
                   and l[1][3][1] in transform}
    # the first curve nodes, in connection order, that a kept layer holds
    in_layers = [l[1][1][1] for l in links if l[1][1][1] in curve_nodes and l[1][2][1] in layers]
    curve_nodes = set(list(dict.fromkeys(in_layers))[:curve_nodes_max])
    keep |= curve_nodes
    keep |= {l[1][1][1] for l in links if l[1][0][1] == b"OP" and l[1][2][1] in curve_nodes}

    def props70(n, wanted):
        p = child(n, "Properties70")
        entries = [e for e in p[2] if wanted is None or e[1][0][1] in wanted] if p else []
        return ("Properties70", [], entries)

    new_objects = []
    for o in objects:
        if o[1][0][1] not in keep and o[0] != "Pose":
            continue
        name = o[0]
        if name == "Model":
            new_objects.append((name, o[1], [child(o, "Version"), props70(o, MODEL_PROPERTIES)]))
        elif name == "NodeAttribute":
            new_objects.append((name, o[1], [c for c in o[2] if c[0] == "TypeFlags"]))
        elif name == "Pose":
            entries = [p for p in o[2] if p[0] == "PoseNode" and child(p, "Node")[1][0][1] in set(kept)]
            if entries:
                rest = [c for c in o[2] if c[0] in ("Type", "Version")]
                count = ("NbPoseNodes", [("I", len(entries))], [])
                new_objects.append((name, o[1], rest + [count] + entries))
        elif name == "AnimationCurve":
            n = len(child(o, "KeyTime")[1][0][1])
            k = min(n, keys)
            body = [c for c in o[2] if c[0] in ("Default", "KeyVer")]
            for field in ("KeyTime", "KeyValueFloat"):
                c = child(o, field)
                body.append((field, [(c[1][0][0], c[1][0][1][:k])], []))
            flags, data = child(o, "KeyAttrFlags"), child(o, "KeyAttrDataFloat")
            if flags and data:
                body.append(("KeyAttrFlags", [("i", flags[1][0][1][:1])], []))
                body.append(("KeyAttrDataFloat", [("f", data[1][0][1][:4])], []))
                body.append(("KeyAttrRefCount", [("i", [k])], []))
            new_objects.append((name, o[1], body))
        else:  # stacks, layers, curve nodes: as they are
            new_objects.append(o)
    keep.add(0)
    new_links = [l for l in links if l[1][1][1] in keep and l[1][2][1] in keep]
    header = ("FBXHeaderExtension", [], [c for c in by_name["FBXHeaderExtension"][2]
                                          if c[0] in ("FBXHeaderVersion", "FBXVersion")])
    settings = by_name["GlobalSettings"]
    wanted = (b"UpAxis", b"UpAxisSign", b"FrontAxis", b"FrontAxisSign", b"CoordAxis", b"CoordAxisSign",
              b"UnitScaleFactor", b"TimeMode", b"TimeSpanStart", b"TimeSpanStop", b"CustomFrameRate")
    settings = ("GlobalSettings", [], [child(settings, "Version"), props70(settings, wanted)])
    out = [header, settings]
    if "Definitions" in by_name:
        # the property templates: an exporter that writes a property only where it differs from its
        # template leaves the rest to it (Blender's animation stacks have no LocalStart of their own)
        kinds = {o[0] for o in new_objects} | {"GlobalSettings"}
        types = []
        for t in by_name["Definitions"][2]:
            if t[0] == "ObjectType" and t[1][0][1].decode("latin1") in kinds:
                templates = [(p[0], p[1], [props70(p, MODEL_PROPERTIES if t[1][0][1] == b"Model" else None)])
                             for p in find(t[2], "PropertyTemplate")]
                types.append((t[0], t[1], find(t[2], "Count") + templates))
        out.append(("Definitions", [], find(by_name["Definitions"][2], "Version") + types))
    out += [("Objects", [], new_objects), ("Connections", [], new_links)]
    if "Takes" in by_name:
        names = {stack_name(s) for s in anim_stacks}
        takes = by_name["Takes"]
        out.append(("Takes", [], [c for c in takes[2] if c[0] == "Current"
                                  or (c[0] == "Take" and c[1][0][1] in names)]))
    return out


def stack_name(s):
    return s[1][1][1].split(b"\x00")[0]


def write_binary(version, top, deflate):
    wide = version >= 7500
    head = "<QQQ" if wide else "<III"
    null = b"\x00" * (25 if wide else 13)

    def prop(t, v):
        if t in SCALARS:
            return t.encode() + struct.pack(SCALARS[t], v)
        if t in ARRAYS:
            raw = struct.pack("<%d%s" % (len(v), ARRAYS[t]), *v)
            encoding = 1 if deflate and len(v) > 1 else 0
            if encoding:
                raw = zlib.compress(raw, 9)
            return t.encode() + struct.pack("<III", len(v), encoding, len(raw)) + raw
        return t.encode() + struct.pack("<I", len(v)) + v

    def node(n, at):
        name, props, children = n
        body = b"".join(prop(t, v) for t, v in props)
        start = at + struct.calcsize(head) + 1 + len(name) + len(body)
        nested = b""
        for c in children:
            nested += node(c, start + len(nested))
        if children or not props:
            nested += null
        end = start + len(nested)
        return struct.pack(head, end, len(props), len(body)) + bytes([len(name)]) + name.encode() + body + nested

    out = MAGIC + struct.pack("<I", version)
    for n in top:
        out += node(n, len(out))
    return out + null


def write_ascii(version, top):
    def value(t, v):
        if t in "SR":
            s = v.decode("latin1")
            if "\x00\x01" in s:  # binary "Name\0\1Class" is ASCII "Class::Name"
                name, cls = s.split("\x00\x01", 1)
                s = f"{cls}::{name}"
            return '"' + s.replace('"', "&quot;") + '"'
        if t == "C":
            return "1" if v else "0"
        return repr(v) if isinstance(v, float) else str(v)

    lines = [f"; FBX {version // 1000}.{version // 100 % 10}.{version % 100 // 10} project file", ""]

    def node(n, depth):
        name, props, children = n
        pad = "\t" * depth
        if len(props) == 1 and props[0][0] in ARRAYS:
            t, v = props[0]
            items = ",".join(value("D" if t in "fd" else "L", x) for x in v)
            lines.append(f"{pad}{name}: *{len(v)} {{")
            lines.append(f"{pad}\ta: {items}")
            lines.append(f"{pad}}}")
            return
        text = ", ".join(value(t, v) for t, v in props)
        if children:
            lines.append(f"{pad}{name}: {text} {{")
            for c in children:
                node(c, depth + 1)
            lines.append(f"{pad}}}")
        else:
            lines.append(f"{pad}{name}: {text}")

    for n in top:
        node(n, 0)
    return ("\n".join(lines) + "\n").encode("latin1")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("input")
    parser.add_argument("prefix")
    parser.add_argument("--joints", type=int, default=3)
    parser.add_argument("--keys", type=int, default=3)
    parser.add_argument("--stacks", type=int, default=1)
    parser.add_argument("--curve-nodes", type=int, default=1000)
    a = parser.parse_args()
    with open(a.input, "rb") as f:
        version, top = parse(f.read())
    small = cut(version, top, a.joints, a.keys, a.stacks, a.curve_nodes)
    outputs = {
        f"{a.prefix}-bin-{version}.fbx": write_binary(version, small, False),
        f"{a.prefix}-zip-{version}.fbx": write_binary(version, small, True),
        f"{a.prefix}-ascii.fbx": write_ascii(version, small),
    }
    for path, data in outputs.items():
        with open(path, "wb") as f:
            f.write(data)
        print(f"{path}: {len(data)} bytes")


if __name__ == "__main__":
    main()
