"""Imports a mocapseg glTF/GLB or USD (.usda) into Blender with its annotation: the source frame rate,
timeline markers at activity starts, C3D events and (an option) episode starts, pose markers at every
body's segment boundaries and floor contacts on that body's action, and an NLA strip per activity and
episode clip.

Blender's glTF importer creates the armature (or marker objects) and one Action per glTF animation, but it
assumes the scene's frame rate, ignores animation extras and makes no timeline markers. This script does
the rest. It reads the glTF JSON itself (GLB header and JSON chunk, or a .gltf file; no dependency beyond
Blender) and relies on what mocapseg's glTF writer puts there:
- `scenes[0].extras.mocapseg.take.frame_rate` (else `.source.frame_rate`): the rate of the keys, Hz; without
  either, the rate is inferred from the take's key count and time span (with a warning);
- `animations[0]`: the full take; `animations[0].extras.markers` = {"name": seconds}, with
  `.extras.marker_kinds` = {"name": "activity" | "episode" | "event"} (a marker without a kind is always
  made); `.extras.mocapseg` = the annotation document;
- a node's `extras.markers` = {"name": seconds} (with `extras.mocapseg.body`): that body's segment
  boundaries. They become pose markers (Action.pose_markers) of the action that animates the body: the
  armature's take action for a joint node (every bone shares the armature's action), each marker object's
  take action for a marker-set body (`extras.mocapseg.marker_nodes`). A pose marker is named like the glTF
  marker, with the body's name in front when the name lacks it ("3 LeftKnee swings back, slowing",
  "pelvis 2 s4"), at round(seconds * rate). They show in the Action editor (View > Show Pose Markers), not
  on the scene timeline;
- the same node's `extras.mocapseg.contacts` = [{start, end, start_time, end_time}]: where the body rests on
  the floor, take frames [start, end) (a foot's stance). Each becomes two more pose markers on the same
  action: "contact <n>" at frame start (the foot strike) and "lift <n>" at frame end (the foot off), n
  counting the body's contacts from 1, named by the same rule ("LeftFoot contact 1", at most 63 bytes, the
  body's name cut first so the number stays); no lift where end is the take's frame count (the take stops
  with the body down). `--no-contact-markers` (the operator's "Contact Markers" box) leaves them out;
- `animations[1..]` with `extras.mocapseg.clip` = {id, label, start_frame, end_frame, start_time, end_time}
  (or those keys directly in `extras.mocapseg`): episode clips over take frames [start_frame, end_frame),
  whose keys are windows of the take's own keys. A strip starts at start_time (else start_frame) and lasts
  as long as the clip's keys.

Blender's stock glTF importer drops the animation extras (markers, clips' kinds and frames, the document):
use this script, not File > Import > glTF, for an annotated file.

USD (.usda written by mocapseg): bpy.ops.wm.usd_import makes the armature (or the points) and its action;
the annotation is read from the layer's customLayerData.mocapseg.annotation (the .usda text is parsed here:
Blender's Python has no pxr module). The same timeline and pose markers (segment boundaries from the
document's segments, contacts from its bodies' `contacts`; timeline markers at the detected gait events of its
`gait_events`, named "Left Foot Strike 1 (detected)" as the glTF's are) are made (pose markers on the
armature's action; a marker-only take has no per-body action in Blender's USD import, so none there), and
the rate comes from timeCodesPerSecond. USD has no clips: no strips.

Three ways to run it:
  blender --python scripts/blender/mocapseg_import.py -- FILE.glb      (Blender opens with the take)
  python scripts/blender/mocapseg_import.py FILE.glb|FILE.usda [--episode-markers] [--no-contact-markers]
      [--save OUT.blend] [--json]                                      (the bpy module)
  File > Import > mocapseg glTF (.glb/.gltf), once installed as an add-on (this file) or as an extension
  (scripts/blender/ with blender_manifest.toml and __init__.py).
From Python: `import_annotated(path) -> dict` (see its docstring).

Frame mapping (found by reading Blender 5.0's importer and checked by scripts/test_blender.py): a key at
glTF time t lands on Blender frame t * fps, so t = 0 is frame 0, whatever scene.frame_start is. Take frame f
(t = f / rate) is therefore Blender frame f; markers go to round(seconds * rate); the scene range becomes
[first key, last key] of the take, normally [0, frames - 1]. The importer stashes every animation in a muted
NLA track starting at scene.frame_start, so frame_start is set to 0 before the import to keep those stashes
aligned with the keys too.

Frame rate: Blender's rate is render.fps / render.fps_base with fps an integer in 1..32767 and fps_base a
float32. As Blender's own BVH importer does, fps is the rate rounded (at least 1, at most 32767) and
fps_base = fps / rate: 120 Hz -> 120/1, a BVH "Frame Time: 0.008333" (120.0048 Hz) -> 120/0.99996, 59.94 Hz
-> 60/1.001; fps / fps_base is the rate to float32's precision (about 1e-7), and the scene reads "120 fps".
Blender 5.0's importer places keys at t * fps * fps_base (it multiplies by fps_base where it should
divide), so the import runs with fps_base = 1, and afterwards every imported key's frame is multiplied by
rate / fps (so take frame k is at frame k exactly, whatever float32 makes of fps_base); both formulas agree
when fps_base is 1, so this stays right once the importer is fixed. glTF times are float32, so take frame k
arrives a few 1e-6 frames off k; keys within 1e-3 of a whole frame are moved onto it.

Importer options (Blender 5.0 offers no bake or resample on import: every glTF key becomes one Blender key,
LINEAR stays LINEAR, STEP becomes CONSTANT): bone_heuristic defaults to "BLENDER", which keeps each bone's
rest orientation equal to its joint node's, so the pose-bone rotation curves are the file's local rotations
(only converted to Blender's axes) and a glTF export gives the same numbers back. "TEMPERANCE" and "FORTUNE"
point bones at their children, which reads better for a skeleton but rotates the rest frames, so the curves
no longer show the source values; world motion is the same with all three (the test checks that). Scene
extras are imported (scene["mocapseg"]["source"]); the annotation document is kept as JSON text in
scene["mocapseg_annotation"], the markers' exact seconds as JSON text in scene["mocapseg_markers"] and
each clip's extras on its Action (action["mocapseg_clip"]).

Episode strips: on every object a clip animates (the armature, or each marker object), a track
"mocapseg episodes" holds one strip per clip (activities first, then episodes), named "<clip name> @<start frame>", playing the Action the
importer made for that clip, extrapolation NOTHING. Clips that overlap in time (episodes of different
bodies) cannot share an NLA track, so they go to "mocapseg episodes 2", "... 3". The take's Action stays
the active one (the importer's choice), so the pose is the take's; clear the active Action to play only
the episodes. Markers are added to the scene's existing ones.

Axes: the importer turns glTF +Y up into Blender +Z up: Blender (x, y, z) = glTF (x, -z, y).
"""

import json
import math
import os
import struct
import sys

import bpy

bl_info = {
    "name": "mocapseg glTF import",
    "author": "mocapseg",
    "version": (0, 1, 0),
    "blender": (5, 0, 0),
    "location": "File > Import > mocapseg glTF (.glb/.gltf)",
    "description": "Imports mocapseg glTF with its frame rate, segment and event markers, episode strips",
    "category": "Import-Export",
}

EPISODE_TRACK = "mocapseg episodes"
FPS_MAX = 32767  # RenderSettings.fps hard maximum in Blender 5.0
HEURISTICS = ("BLENDER", "TEMPERANCE", "FORTUNE")


class MocapsegImportError(Exception):
    """A file this script cannot use; the message names the file and what was wrong."""


# ---------------------------------------------------------------------------------------------------------
# Reading the glTF JSON (no Blender needed).


def read_gltf_json(path):
    """The glTF JSON of a .glb (header + first chunk) or .gltf file, as a dict."""
    with open(path, "rb") as fh:
        data = fh.read()
    if data[:4] == b"glTF":
        if len(data) < 20:
            raise MocapsegImportError("%s: byte %d: GLB shorter than its 20-byte header" % (path, len(data)))
        _, version, total = struct.unpack_from("<4sII", data, 0)
        if version != 2:
            raise MocapsegImportError("%s: byte 4: GLB version %d, expected 2" % (path, version))
        if total > len(data):
            raise MocapsegImportError("%s: byte 8: GLB length %d exceeds the file's %d bytes"
                                      % (path, total, len(data)))
        chunk_len, chunk_type = struct.unpack_from("<II", data, 12)
        if chunk_type != 0x4E4F534A:
            raise MocapsegImportError("%s: byte 16: first GLB chunk is 0x%08x, expected JSON"
                                      % (path, chunk_type))
        if 20 + chunk_len > total:
            raise MocapsegImportError("%s: byte 12: JSON chunk of %d bytes runs past the GLB end"
                                      % (path, chunk_len))
        text = data[20:20 + chunk_len]
    else:
        text = data
    try:
        doc = json.loads(text.decode("utf-8"))
    except (UnicodeDecodeError, ValueError) as e:
        raise MocapsegImportError("%s: glTF JSON does not parse: %s" % (path, e)) from None
    if not isinstance(doc, dict):
        raise MocapsegImportError("%s: glTF JSON is not an object" % path)
    return doc


def _dict(value):
    return value if isinstance(value, dict) else {}


def _number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def scene_meta(doc):
    """scenes[scene].extras.mocapseg ({"source": ..., "take": ...}), or {}."""
    scenes = doc.get("scenes") if isinstance(doc.get("scenes"), list) else []
    idx = doc.get("scene", 0)
    if not isinstance(idx, int) or not 0 <= idx < len(scenes):
        idx = 0
    if not scenes:
        return {}
    return _dict(_dict(_dict(scenes[idx]).get("extras")).get("mocapseg"))


def key_rate(doc):
    """(rate, where) of the keys from the metadata: the take's rate (`take.frame_rate`, which differs from
    the source's after a resample such as `convert --fps 30`), else `source.frame_rate`; (None, None)."""
    meta = scene_meta(doc)
    for where in ("take", "source"):
        rate = _dict(meta.get(where)).get("frame_rate")
        if _number(rate) and rate > 0:
            return rate, where
    return None, None


def clip_info(anim):
    """An episode clip's extras: extras.mocapseg.clip, or extras.mocapseg itself when it has start_frame or
    start_time (the glTF writer's own clip form); {} for an animation that is no clip."""
    meta = _dict(_dict(anim.get("extras")).get("mocapseg"))
    clip = _dict(meta.get("clip"))
    if clip:
        return clip
    return meta if ("start_frame" in meta or "start_time" in meta) else {}


def animations(doc):
    anims = doc.get("animations")
    return [a if isinstance(a, dict) else {} for a in anims] if isinstance(anims, list) else []


def time_range(doc, anim):
    """(min, max) seconds over the animation's sampler inputs, from the accessors' required min/max."""
    accessors = doc.get("accessors") if isinstance(doc.get("accessors"), list) else []
    lo, hi = math.inf, -math.inf
    for s in anim.get("samplers") or []:
        i = _dict(s).get("input")
        if isinstance(i, int) and 0 <= i < len(accessors):
            acc = _dict(accessors[i])
            mn, mx = acc.get("min"), acc.get("max")
            if isinstance(mn, list) and mn and _number(mn[0]):
                lo = min(lo, mn[0])
            if isinstance(mx, list) and mx and _number(mx[0]):
                hi = max(hi, mx[0])
    return (lo, hi) if lo <= hi else None


def infer_rate(doc, anim):
    """A rate from the take's first sampler input, (count - 1) / (max - min), for files without metadata."""
    accessors = doc.get("accessors") if isinstance(doc.get("accessors"), list) else []
    for s in anim.get("samplers") or []:
        i = _dict(s).get("input")
        if isinstance(i, int) and 0 <= i < len(accessors):
            acc = _dict(accessors[i])
            n, mn, mx = acc.get("count"), acc.get("min"), acc.get("max")
            if isinstance(n, int) and n > 1 and isinstance(mn, list) and isinstance(mx, list) and mn and mx \
                    and _number(mn[0]) and _number(mx[0]) and mx[0] > mn[0]:
                rate = (n - 1) / (mx[0] - mn[0])
                near = round(rate)
                return float(near) if near > 0 and abs(rate - near) < 1e-3 * rate else rate
    return None


def _f32(x):
    return struct.unpack("<f", struct.pack("<f", x))[0]


def fps_representation(rate):
    """(fps, fps_base) for Blender, as its BVH importer sets them: fps the rate rounded to an int in
    1..32767, fps_base = fps / rate as a float32 (Blender's type), which must lie in 1e-5..1e6.
    120 -> (120, 1.0); 120.0048 -> (120, 0.99996); 59.94 -> (60, 1.001001); 0.5 -> (1, 2.0)."""
    if not (_number(rate) and rate > 0):
        raise MocapsegImportError("frame rate %r is not a positive number" % (rate,))
    fps = min(FPS_MAX, max(1, int(math.floor(rate + 0.5))))
    base = _f32(fps / rate)
    if not 1e-5 <= base <= 1e6:
        raise MocapsegImportError("frame rate %r Hz is outside what Blender can represent" % (rate,))
    return fps, base


def _unused_name(taken, desired):
    """The track name Blender's importer gives an animation (blender_gltf.py find_unused_name): at most 63
    UTF-8 bytes, '.001', '.002', ... on repeats within the file."""
    stem, suffix, n = desired[:63], "", 1
    while True:
        name = stem + suffix
        if len(name.encode("utf-8")) > 63:
            stem = stem[:-1]
            continue
        if name not in taken:
            return name
        suffix = ".%03d" % n
        n += 1


def track_names(doc):
    taken, names = set(), []
    for i, a in enumerate(animations(doc)):
        desired = a.get("name") if isinstance(a.get("name"), str) and a.get("name") else "Anim_%d" % i
        name = _unused_name(taken, desired)
        taken.add(name)
        names.append(name)
    return names


def cut_name(name, limit=63):
    """`name` cut to at most `limit` UTF-8 bytes on a character boundary (Blender's name limit is 63)."""
    while len(name.encode("utf-8")) > limit:
        name = name[:-1]
    return name


def strip_name(clip_name, start):
    """An episode strip's name: the clip's animation name and its start frame, '0:walk @24' (repeats of an
    episode share the animation name); the name is cut so the ' @start' part always fits in 63 bytes."""
    suffix = " @%d" % start
    return cut_name(clip_name, 63 - len(suffix)) + suffix


def frame_of(seconds, rate):
    """Blender frame of a time on the take's timeline (t = 0 is frame 0; halves round up)."""
    return int(math.floor(seconds * rate + 0.5))


# ---------------------------------------------------------------------------------------------------------
# Blender side.


def _fcurves(action):
    for layer in action.layers:
        for strip in layer.strips:
            for bag in strip.channelbags:
                yield from bag.fcurves


def _retime_keys(action, factor, snap=1e-3):
    """Multiplies every key's frame by `factor`, then moves keys within `snap` of a whole frame onto it.
    glTF times are float32, so take frame k arrives as k/rate rounded, a few 1e-6 frames off k; snapping puts
    it back on frame k (scene.frame_set(k) then shows exactly key k, not a blend with its neighbour)."""
    import numpy as np

    for fc in _fcurves(action):
        n = len(fc.keyframe_points)
        if n == 0:
            continue
        arrays = {}
        for prop in ("co", "handle_left", "handle_right"):
            a = np.empty(2 * n, dtype=np.float32)
            fc.keyframe_points.foreach_get(prop, a)
            arrays[prop] = a.astype(np.float64)
        x = arrays["co"][0::2] * factor
        r = np.round(x)
        shift = np.where(np.abs(x - r) < snap, r - x, 0.0)
        arrays["co"][0::2] = x + shift
        for prop in ("handle_left", "handle_right"):
            arrays[prop][0::2] = arrays[prop][0::2] * factor + shift
        for prop, a in arrays.items():
            fc.keyframe_points.foreach_set(prop, a.astype(np.float32))
        fc.update()


def _place_strip(obj, name, start, action, slot):
    """Adds a strip to the first 'mocapseg episodes' track with room (creating tracks as needed; episodes of
    different bodies may overlap in time and an NLA track cannot hold overlapping strips)."""
    ad = obj.animation_data
    ours = [t for t in ad.nla_tracks if t.name == EPISODE_TRACK or t.name.startswith(EPISODE_TRACK + " ")]
    for track in ours + [None]:
        if track is None:
            track = ad.nla_tracks.new()
            track.name = EPISODE_TRACK if not ours else "%s %d" % (EPISODE_TRACK, len(ours) + 1)
        try:
            strip = track.strips.new(name, start, action)
        except RuntimeError:
            continue
        strip.action_slot = slot
        a0, a1 = action.frame_range
        strip.action_frame_start = a0
        strip.action_frame_end = a1
        strip.extrapolation = "NOTHING"
        strip.blend_type = "REPLACE"
        return track, strip
    raise MocapsegImportError("Blender refused an NLA strip %r at frame %d on %r" % (name, start, obj.name))


def gait_event_entries(annotation):
    """[(name, frame, "event")] of the annotation's `gait_events` (`--gait-events`), named as the glTF
    writer names their markers: "<context> <label> <n> (detected)", n counting each side and kind from 1."""
    out, counts = [], {}
    for e in _dict(annotation).get("gait_events") or []:
        e = _dict(e)
        key = (e.get("context"), e.get("label"))
        counts[key] = counts.get(key, 0) + 1
        name = " ".join(str(p) for p in (e.get("context"), e.get("label"), counts[key]) if p) + " (detected)"
        out.append((name, e.get("frame"), "event"))
    return out


def marker_wanted(kind, episode_markers):
    """Whether a take marker of this kind becomes a timeline marker: activities, events and markers without
    a kind always; episodes only when asked."""
    return kind != "episode" or episode_markers


def pose_marker_name(body, name):
    """A pose marker's name: the glTF marker's, with the body's name in front when it lacks it; cut to
    Blender's 63 bytes."""
    return cut_name(name if body and body in name else ("%s %s" % (body, name)).strip())


def contact_marker_name(body, word, n):
    """A contact's pose-marker name, `<body> contact <n>` or `<body> lift <n>` (word "contact" or "lift", n
    from 1): pose_marker_name's rule (the body's name in front when the name lacks it, at most 63 bytes), but
    the name is cut before " <n>" so that the number always survives and a body's contacts stay distinct."""
    name = "%s %d" % (word, n)
    suffix = " %d" % n
    stem = word if body and body in name else ("%s %s" % (body, word)).strip()
    return cut_name(stem, 63 - len(suffix)) + suffix


def contact_entries(body, contacts, frames):
    """[(name, frame, kind)] of a body's contacts (annotation `contacts`: [{start, end, ...}], frames
    [start, end) of the take): `contact <n>` at each start (the foot strike) and `lift <n>` at each end (the
    foot off), n counting the body's contacts from 1; no lift at an end equal to the take's frame count
    `frames` (None: unknown), where the take stops with the body still down. Entries without integer
    frames are skipped."""
    out = []
    for n, c in enumerate(contacts if isinstance(contacts, list) else [], 1):
        c = _dict(c)
        start, end = c.get("start"), c.get("end")
        if isinstance(start, int) and not isinstance(start, bool):
            out.append((contact_marker_name(body, "contact", n), start, "contact"))
        if isinstance(end, int) and not isinstance(end, bool) and end != frames:
            out.append((contact_marker_name(body, "lift", n), end, "lift"))
    return out


def body_markers(doc):
    """[(node name, body, {marker name: seconds}, is_joint, [marker node names], [contacts])] of every node
    whose extras carry segment-boundary markers (contacts: extras.mocapseg.contacts, [] without)."""
    nodes = doc.get("nodes") if isinstance(doc.get("nodes"), list) else []
    out = []
    for node in nodes:
        node = _dict(node)
        extras = _dict(node.get("extras"))
        marks = _dict(extras.get("markers"))
        meta = _dict(extras.get("mocapseg"))
        if not marks and not meta.get("contacts"):
            continue
        body = meta.get("body") if isinstance(meta.get("body"), str) else str(node.get("name", ""))
        members = [_dict(nodes[i]).get("name") for i in meta.get("marker_nodes") or []
                   if isinstance(i, int) and 0 <= i < len(nodes)]
        contacts = meta.get("contacts") if isinstance(meta.get("contacts"), list) else []
        out.append((str(node.get("name", "")), body, marks, "joint" in meta, [m for m in members if m],
                    contacts))
    return out


def _usd_string(text, at):
    """The usda string starting at text[at] == '"': (value, index after the closing quote)."""
    out, i = [], at + 1
    escapes = {'"': '"', "\\": "\\", "n": "\n", "r": "\r", "t": "\t"}
    while i < len(text):
        c = text[i]
        if c == '"':
            return "".join(out), i + 1
        if c == "\\" and i + 1 < len(text):
            e = text[i + 1]
            if e == "x" and i + 3 < len(text):
                out.append(chr(int(text[i + 2:i + 4], 16)))
                i += 4
                continue
            out.append(escapes.get(e, e))
            i += 2
            continue
        out.append(c)
        i += 1
    raise ValueError("string not closed")


def read_usda_annotation(path):
    """(rate, annotation dict or None) of a .usda mocapseg wrote: timeCodesPerSecond and the JSON text in
    customLayerData.mocapseg.annotation."""
    try:
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
    except UnicodeDecodeError as e:
        raise MocapsegImportError("%s: byte %d: not UTF-8 text (a .usdc? only .usda is read)"
                                  % (path, e.start)) from None
    if not text.startswith("#usda"):
        raise MocapsegImportError("%s: line 1: expected '#usda 1.0' (only text USD is read)" % path)
    head = text[:text.find("\ndef ") if "\ndef " in text else len(text)]
    rate = None
    for key in ("timeCodesPerSecond", "framesPerSecond"):
        k = head.find("\n    %s = " % key)
        if k >= 0 and rate is None:
            value = head[k:].split("=", 1)[1].split("\n", 1)[0].strip()
            try:
                rate = float(value)
            except ValueError:
                line = head[:k].count("\n") + 2
                raise MocapsegImportError("%s: line %d: %s = %r is not a number" % (path, line, key, value)) \
                    from None
    annotation = None
    k = head.find("string annotation = ")
    if k >= 0:
        at = k + len("string annotation = ")
        line = head[:k].count("\n") + 1
        try:
            raw, _ = _usd_string(head, at)
            annotation = json.loads(raw)
        except ValueError as e:
            raise MocapsegImportError("%s: line %d: customLayerData.mocapseg.annotation does not parse: %s"
                                      % (path, line, e)) from None
    return rate, annotation


def _add_pose_markers(action, entries):
    """Adds (name, frame, kind) entries as pose markers of `action`; [(name made, frame, kind)]."""
    made = []
    for name, frame, kind in entries:
        m = action.pose_markers.new(name)
        m.frame = frame
        made.append((m.name, frame, kind))
    return made


def import_usd_annotated(path, episode_markers=False, contact_markers=True):
    """Imports a mocapseg .usda into the context scene with bpy.ops.wm.usd_import, then applies the
    annotation found in its customLayerData (see the module doc). Returns the same dict as
    import_annotated (strips empty)."""
    path = os.path.abspath(path)
    rate, annotation = read_usda_annotation(path)
    warnings = []
    scene = bpy.context.scene
    if rate is None or not (rate > 0):
        rate = scene.render.fps / scene.render.fps_base
        warnings.append("%s: no timeCodesPerSecond; kept the scene's %g fps" % (path, rate))
    fps, fps_base = fps_representation(rate)
    objects_before = set(bpy.data.objects)
    result = bpy.ops.wm.usd_import(filepath=path, set_frame_range=True)
    if "FINISHED" not in result:
        raise MocapsegImportError("%s: Blender's USD importer returned %s" % (path, result))
    scene.render.fps, scene.render.fps_base = fps, fps_base
    new_objects = [o for o in bpy.data.objects if o not in objects_before]
    arms = [o for o in new_objects if o.type == "ARMATURE"]
    frames = annotation.get("frames") if isinstance(annotation, dict) else None
    if isinstance(frames, int) and frames > 0:
        scene.frame_start, scene.frame_end = 0, frames - 1
    markers, pose_markers = [], []
    if annotation is None:
        warnings.append("%s: no mocapseg annotation in customLayerData; no markers" % path)
    else:
        scene["mocapseg_annotation"] = json.dumps(annotation)
        whole = _dict(annotation.get("whole_body"))
        entries = []
        for a in whole.get("activities") or []:
            entries.append(("%s:%s" % (a.get("id"), a.get("label")), a.get("start"), "activity"))
        if episode_markers:
            for e in whole.get("episodes") or []:
                entries.append(("%s:%s" % (e.get("id"), e.get("label")), e.get("start"), "episode"))
        entries.extend(gait_event_entries(annotation))
        taken = set()
        for name, frame, kind in entries:
            if not isinstance(frame, int):
                continue
            base, n = cut_name(name), 1
            while base in taken:
                n += 1
                base = cut_name(name, 63 - len(" #%d" % n)) + " #%d" % n
            taken.add(base)
            m = scene.timeline_markers.new(base, frame=frame)
            markers.append({"name": m.name, "source_name": name, "seconds": frame / rate, "frame": frame,
                            "kind": kind})
        for body in annotation.get("bodies") or []:
            name = body.get("name")
            arm = next((o for o in arms if name in o.data.bones), None)
            action = arm.animation_data.action if arm is not None and arm.animation_data else None
            if action is None:
                continue
            seen = set()
            todo = []
            for k, g in enumerate(body.get("segments") or []):
                label = g.get("label") or ("s%d" % g["symbol"] if isinstance(g.get("symbol"), int) else "")
                base = ("%d %s" % (k, label)).strip()
                n, mk = 1, base
                while mk in seen:
                    n += 1
                    mk = "%s #%d" % (base, n)
                seen.add(mk)
                todo.append((pose_marker_name(name, mk), g.get("start", 0), "segment"))
            if contact_markers:
                take_frames = frames if isinstance(frames, int) else None
                todo += contact_entries(name, body.get("contacts"), take_frames)
            for made, frame, kind in _add_pose_markers(action, todo):
                pose_markers.append({"owner": arm.name, "body": name, "action": action.name, "name": made,
                                     "frame": frame, "kind": kind})
    return {
        "file": path, "rate": rate, "fps": scene.render.fps, "fps_base": scene.render.fps_base,
        "frame_start": scene.frame_start, "frame_end": scene.frame_end,
        "objects": sorted(o.name for o in new_objects), "armatures": sorted(o.name for o in arms),
        "actions": [a.animation_data.action.name for a in arms if a.animation_data and a.animation_data.action],
        "markers": markers, "pose_markers": pose_markers, "strips": [], "warnings": warnings,
    }


def import_annotated(path, bone_heuristic="BLENDER", episode_markers=False, contact_markers=True):
    """Imports the glTF/GLB (or .usda: see import_usd_annotated) at `path` into the context scene (Blender's
    importers only import there) with its annotation. `bone_heuristic`: "BLENDER" (default), "TEMPERANCE"
    or "FORTUNE" (see the module doc). `episode_markers`: timeline markers at episode starts too.
    `contact_markers`: pose markers at every body's contacts with the floor (default; see the module doc).

    Returns a dict:
      file, rate (Hz), fps, fps_base, frame_start, frame_end,
      objects: names of the objects created; armatures: the armature objects among them;
      actions: the Blender Action of each glTF animation, in file order (None if it animated nothing);
      markers: [{name, source_name, seconds, frame, kind}] as created in scene.timeline_markers (name is
        source_name cut to Blender's 63 bytes; kind "activity", "episode", "event" or None);
      pose_markers: [{owner, body, action, name, frame, kind}]: the pose markers made, kind "segment" (a
        segment boundary), "contact" or "lift" (a contact's start or end);
      strips: [{object, track, name, action, frame_start, frame_end}] of the episode NLA strips;
      warnings: [str] (missing metadata, an importer that placed keys unexpectedly, ...).
    Raises MocapsegImportError for a file it cannot use.
    """
    if bone_heuristic not in HEURISTICS:
        raise MocapsegImportError("bone_heuristic %r, expected one of %s"
                                  % (bone_heuristic, ", ".join(HEURISTICS)))
    if path.lower().endswith(".usda"):
        return import_usd_annotated(path, episode_markers=episode_markers, contact_markers=contact_markers)
    path = os.path.abspath(path)
    doc = read_gltf_json(path)
    anims = animations(doc)
    names = track_names(doc)
    warnings = []
    scene = bpy.context.scene

    rate, _ = key_rate(doc)
    if rate is None:
        rate = infer_rate(doc, anims[0]) if anims else None
        if rate is None:
            rate = scene.render.fps / scene.render.fps_base
            warnings.append("%s: no source frame rate and no animation to infer one; kept the scene's %g fps"
                            % (path, rate))
        else:
            warnings.append("%s: no frame rate in scenes[0].extras.mocapseg; inferred %g Hz from the keys"
                            % (path, rate))
    fps, fps_base = fps_representation(rate)
    if abs(fps / fps_base - rate) > 1e-4 * rate:
        warnings.append("%s: %r Hz is stored as %d/%g fps in Blender (off by %.3g Hz)"
                        % (path, rate, fps, fps_base, fps / fps_base - rate))

    # Before the import: keys land at t * fps * fps_base (see the module doc), stashes at frame_start.
    scene.render.fps = fps
    scene.render.fps_base = 1.0
    scene.frame_start = 0
    objects_before = set(bpy.data.objects)
    actions_before = set(bpy.data.actions)
    result = bpy.ops.import_scene.gltf(filepath=path, bone_heuristic=bone_heuristic)
    if "FINISHED" not in result:
        raise MocapsegImportError("%s: Blender's glTF importer returned %s" % (path, result))
    new_objects = [o for o in bpy.data.objects if o not in objects_before]
    new_actions = [a for a in bpy.data.actions if a not in actions_before]

    # Which action holds which glTF animation: the importer stashes each one in a track named as below.
    stash = {}  # track name -> [(object, action, slot)]
    for obj in new_objects:
        ad = obj.animation_data
        for track in ad.nla_tracks if ad else []:
            for st in track.strips:
                if st.action is not None:
                    stash.setdefault(track.name, []).append((obj, st.action, st.action_slot))

    for action in new_actions:
        _retime_keys(action, rate / fps)
    for entries in stash.values():
        for obj, action, _ in entries:
            for track in obj.animation_data.nla_tracks:
                for st in track.strips:
                    if st.action == action:
                        # The importer sized its stash strips to the keys before they were retimed.
                        a0, a1 = action.frame_range
                        st.action_frame_start, st.action_frame_end = a0, a1
    scene.render.fps_base = fps_base

    action_names = []
    for i, name in enumerate(names):
        acts = {e[1] for e in stash.get(name, [])}
        action_names.append(next(iter(acts)).name if len(acts) == 1 else None)
        if len(acts) > 1:
            warnings.append("%s: animation %d became %d actions" % (path, i, len(acts)))

    # The take's range, and a check that keys landed where the module doc says.
    take_range = time_range(doc, anims[0]) if anims else None
    if take_range is not None:
        first, last = frame_of(take_range[0], rate), frame_of(take_range[1], rate)
        take_action = bpy.data.actions.get(action_names[0]) if action_names and action_names[0] else None
        if take_action is not None:
            got = tuple(take_action.frame_range)
            want = (take_range[0] * rate, take_range[1] * rate)
            if abs(got[0] - want[0]) > 1e-3 or abs(got[1] - want[1]) > 1e-3:
                warnings.append("%s: the importer put the take at frames %.4f..%.4f, expected %.4f..%.4f"
                                % (path, got[0], got[1], want[0], want[1]))
        scene.frame_start, scene.frame_end = first, max(first, last)
    scene.frame_set(scene.frame_start)

    # Annotation: markers, the document, clips.
    markers = []
    extras0 = _dict(anims[0].get("extras")) if anims else {}
    raw = _dict(extras0.get("markers"))
    kinds = _dict(extras0.get("marker_kinds"))
    for name, seconds in sorted(raw.items(), key=lambda kv: (kv[1] if _number(kv[1]) else 0.0, kv[0])):
        if not _number(seconds):
            warnings.append("%s: marker %r has time %r, not a number; skipped" % (path, name, seconds))
            continue
        kind = kinds.get(name) if isinstance(kinds.get(name), str) else None
        if not marker_wanted(kind, episode_markers):
            continue
        frame = frame_of(seconds, rate)
        m = scene.timeline_markers.new(str(name), frame=frame)
        markers.append({"name": m.name, "source_name": name, "seconds": seconds, "frame": frame, "kind": kind})
    if raw:
        # JSON text, not an ID property group: those keys are limited to 63 bytes, marker names are not.
        scene["mocapseg_markers"] = json.dumps({m["source_name"]: m["seconds"] for m in markers})
    if "mocapseg" in extras0:
        scene["mocapseg_annotation"] = json.dumps(extras0["mocapseg"])

    # Segment boundaries and contacts: pose markers on the action that animates each body.
    take_actions = {obj.name: (obj, action) for obj, action, _ in stash.get(names[0], [])} if names else {}
    take_frames = _dict(scene_meta(doc).get("take")).get("frames")
    if not isinstance(take_frames, int):
        take_frames = _dict(extras0.get("mocapseg")).get("frames")
    take_frames = take_frames if isinstance(take_frames, int) else None
    pose_markers = []
    for node, body, marks, is_joint, members, contacts in body_markers(doc):
        owners = []
        if is_joint:
            owners = [(o, a) for o, a in take_actions.values() if o.type == "ARMATURE" and node in o.data.bones]
        else:
            owners = [take_actions[m] for m in members if m in take_actions]
        if not owners:
            warnings.append("%s: body %r has segment or contact markers but no imported action; no pose "
                            "markers" % (path, body))
            continue
        todo = []
        for name, seconds in sorted(marks.items(), key=lambda kv: (kv[1] if _number(kv[1]) else 0.0, kv[0])):
            if _number(seconds):
                todo.append((pose_marker_name(body, name), frame_of(seconds, rate), "segment"))
        if contact_markers:
            todo += contact_entries(body, contacts, take_frames)
        for obj, action in owners:
            for made, frame, kind in _add_pose_markers(action, todo):
                pose_markers.append({"owner": obj.name, "body": body, "action": action.name, "name": made,
                                     "frame": frame, "kind": kind})

    strips = []
    clips = []
    for i, a in enumerate(anims):
        clip = clip_info(a)
        if i == 0 or not clip:
            continue
        if _number(clip.get("start_time")):
            start = frame_of(clip["start_time"], rate)
        elif isinstance(clip.get("start_frame"), int):
            start = clip["start_frame"]
        else:
            warnings.append("%s: clip %r has no start_time or start_frame; no strip" % (path, names[i]))
            continue
        clips.append((start, i, clip))
    for start, i, clip in sorted(clips, key=lambda c: (c[0], c[1])):
        entries = stash.get(names[i], [])
        if not entries:
            warnings.append("%s: clip %r animated nothing Blender imported; no strip" % (path, names[i]))
        for obj, action, slot in entries:
            action["mocapseg_clip"] = {k: v for k, v in clip.items() if isinstance(v, (int, float, str))}
            own = anims[i].get("name")
            base = own if isinstance(own, str) and own else names[i]
            track, strip = _place_strip(obj, strip_name(base, start), start, action, slot)
            strips.append({"object": obj.name, "track": track.name, "name": strip.name, "action": action.name,
                           "frame_start": strip.frame_start, "frame_end": strip.frame_end})

    return {
        "file": path,
        "rate": rate,
        "fps": scene.render.fps,
        "fps_base": scene.render.fps_base,
        "frame_start": scene.frame_start,
        "frame_end": scene.frame_end,
        "objects": sorted(o.name for o in new_objects),
        "armatures": sorted(o.name for o in new_objects if o.type == "ARMATURE"),
        "actions": action_names,
        "markers": markers,
        "pose_markers": pose_markers,
        "strips": strips,
        "warnings": warnings,
    }


# ---------------------------------------------------------------------------------------------------------
# Add-on / extension: File > Import > mocapseg glTF (.glb/.gltf).

try:
    from bpy_extras.io_utils import ImportHelper
except ImportError:  # pragma: no cover - bpy always has it
    ImportHelper = object


# The dict import_annotated returned on the operator's last successful run (None before): an operator
# returns only its status, and scripts (scripts/test_blender.py --extension) want what was made.
last_import = None


class IMPORT_SCENE_OT_mocapseg_gltf(bpy.types.Operator, ImportHelper):
    """Import a mocapseg glTF/GLB with its frame rate, segment and event markers and episode strips"""

    bl_idname = "import_scene.mocapseg_gltf"
    bl_label = "mocapseg glTF (.glb/.gltf)"
    bl_options = {"REGISTER", "UNDO"}

    filename_ext = ".glb"
    filter_glob: bpy.props.StringProperty(default="*.glb;*.gltf;*.usda", options={"HIDDEN"})
    episode_markers: bpy.props.BoolProperty(
        name="Episode Markers", default=False,
        description="Timeline markers at episode starts too (activities and events always get one)")
    contact_markers: bpy.props.BoolProperty(
        name="Contact Markers", default=True,
        description="Pose markers where each body touches the floor (contact <n>) and leaves it (lift <n>)")
    bone_heuristic: bpy.props.EnumProperty(
        name="Bone Dir",
        items=(("BLENDER", "Blender", "Bones keep their joints' rest orientation: curves show the file's"),
               ("TEMPERANCE", "Temperance", "Bones point along the local axis closest to their child"),
               ("FORTUNE", "Fortune", "Bones point at their child")),
        default="BLENDER",
    )

    def execute(self, context):
        try:
            r = import_annotated(self.filepath, bone_heuristic=self.bone_heuristic,
                                 episode_markers=self.episode_markers, contact_markers=self.contact_markers)
        except MocapsegImportError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        global last_import
        last_import = r
        for w in r["warnings"]:
            self.report({"WARNING"}, w)
        self.report({"INFO"}, "mocapseg: %g Hz, %d actions, %d markers, %d episode strips"
                    % (r["rate"], len(r["actions"]), len(r["markers"]), len(r["strips"])))
        return {"FINISHED"}


def _menu(self, context):
    self.layout.operator(IMPORT_SCENE_OT_mocapseg_gltf.bl_idname, text="mocapseg glTF (.glb/.gltf)")


def register():
    bpy.utils.register_class(IMPORT_SCENE_OT_mocapseg_gltf)
    bpy.types.TOPBAR_MT_file_import.append(_menu)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(_menu)
    bpy.utils.unregister_class(IMPORT_SCENE_OT_mocapseg_gltf)


# ---------------------------------------------------------------------------------------------------------
# Command line.


def main(argv):
    import argparse

    p = argparse.ArgumentParser(prog="mocapseg_import.py",
                                description="Import a mocapseg glTF/GLB into Blender with its annotation.")
    p.add_argument("file", help=".glb, .gltf or .usda written by mocapseg")
    p.add_argument("--episode-markers", action="store_true", help="timeline markers at episode starts too")
    p.add_argument("--no-contact-markers", dest="contact_markers", action="store_false",
                   help="no pose markers at the bodies' floor contacts (contact <n>, lift <n>)")
    p.add_argument("--bone-heuristic", choices=HEURISTICS, default="BLENDER")
    p.add_argument("--save", metavar="OUT.blend", help="save the scene as a .blend afterwards")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--empty", action="store_true", help="start from an empty scene (drops the default cube)")
    args = p.parse_args(argv)
    if args.empty:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        r = import_annotated(args.file, bone_heuristic=args.bone_heuristic,
                             episode_markers=args.episode_markers, contact_markers=args.contact_markers)
    except (MocapsegImportError, OSError) as e:
        print("mocapseg_import: %s" % e, file=sys.stderr)
        return 1
    for w in r["warnings"]:
        print("mocapseg_import: warning: %s" % w, file=sys.stderr)
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
    if args.json:
        print(json.dumps(r, indent=1))
    else:
        print("mocapseg_import: %s: %g Hz (fps %d/%g), frames %d..%d, %d objects, %d actions, %d markers, "
              "%d pose markers, %d strips" % (r["file"], r["rate"], r["fps"], r["fps_base"], r["frame_start"],
                                              r["frame_end"], len(r["objects"]), len(r["actions"]),
                                              len(r["markers"]), len(r["pose_markers"]), len(r["strips"])))
    return 0


if __name__ == "__main__":
    # `blender --python this.py -- FILE` puts our arguments after "--"; the bpy module gets them directly.
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    code = main(argv)
    if bpy.app.background or "--" not in sys.argv:
        sys.exit(code)
