"""Imports mocapseg glTF/GLB files into real Blender (the bpy module, headless) with
scripts/blender/mocapseg_import.py and checks the result against EXPECT files written independently of
Blender.

Usage (exit status 0 only if every check passed; the last line is a one-line summary with figures):
  .venv-blender/bin/python scripts/test_blender.py FILE.glb|FILE.usda EXPECT.json [... ...]
  .venv-blender/bin/python scripts/test_blender.py --fixtures
      builds scripts/blender/make_fixtures.py's fixtures in a temporary directory and tests them, then also
      the add-on operator (register, File > Import operator, unregister) and the extension (manifest
      validated, built and installed into a throw-away Blender user directory, its operator run).
  .venv-blender/bin/python scripts/test_blender.py --extension ZIP FILE.glb|FILE.usda EXPECT.json [... ...]
      the add-on as users install it: ZIP (the extension as scripts/build_blender_extension.sh builds it) is
      installed and enabled with bpy.ops.extensions.package_install_files into a temporary Blender user
      directory (extensions repository user_default), and every file is imported through its operator
      (bpy.ops.import_scene.mocapseg_gltf, what File > Import > mocapseg glTF runs); the script's helpers
      come from the installed package (bl_ext.user_default.mocapseg_import), not from the source tree. The
      zip must hold nothing the manifest's [build] paths_exclude_pattern excludes.
  Options: --heuristics BLENDER,TEMPERANCE,FORTUNE  bone heuristics to import with (default: all three; the
           world positions must not depend on it).  --quiet  only failures and the summary.

EXPECT format (JSON object; "schema": "mocapseg-blender-expect/1"). Frames are the take's frames: 0-based,
frame f is at t = f / rate seconds on the glTF timeline. (The test maps take frame f to Blender frame f: that
is where Blender's importer puts t = f / rate once the scene rate is the source's; checking it is the point.)
  rate         number, Hz: the source frame rate; the scene must end with fps == round(rate) and
               fps / fps_base == rate within 1e-6 (relative; float32's precision, the issue asks 1e-4), as
               Blender's BVH importer sets them (120.0048 Hz: 120 / 0.99996).
  frame_end    int: the last take frame; the scene's range must be [0, frame_end].
  bones        int: bones of the single armature; 0 means no armature may be created (marker takes).
               Blender makes one bone per skin joint (plus any non-joint node between the armature root
               and a joint), so for mocapseg's BVH output this is the skin's joint count.
  objects      [str], optional: node names that must exist as Blender objects (e.g. the C3D markers).
  actions      [str]: the glTF animation names in file order (take first, then the episode clips); the
               import must make one Action for each, named so (Blender appends .001, .002 to a repeated
               name; the check ignores such a suffix. Names are compared cut to Blender's 63 UTF-8 bytes,
               here and for markers and strips).
  markers      [{"name": str, "frame": int, "kind": str (optional)}]: exactly the timeline markers
               expected, in any order; an event between frames is expected at round(seconds * rate). A
               marker of kind "episode" is expected only when the import asks for episode markers: the
               BLENDER heuristic's import does (--episode-markers), the others do not, so both ways are
               held to the file.
  pose_markers [{"owner": str, "name": str, "frame": int, "kind": str (optional)}], optional: every
               body's segment boundaries (kind "segment") and floor contacts ("contact <n>" at a contact's
               start, kind "contact"; "lift <n>" at its end, kind "lift"); owner is a bone (the pose
               markers are on its armature's take action, which every bone shares) or a marker object (on
               that object's take action). Each such action must have exactly these pose markers, and the
               scene timeline none of them. Contact and lift markers are expected only when the import asks
               for them: every import does (the script's default) but the FORTUNE heuristic's and the USD
               import without episode markers, which pass contact_markers=False, so both ways are held.
  strips       [{"name": str, "frame_start": int, "frame_end": int}]: one per activity and episode clip; name is the
               clip's glTF animation name, frame_start its first frame, frame_end the last frame its keys
               cover (inclusive). Every object that carries the clip (the armature, or each marker object)
               must have exactly these strips on its "mocapseg episodes" track(s) (±1e-3 frame), named
               "<name> @<frame_start>", each playing that clip's Action.
  positions    [{"node": str, "frame": int, "position": [x, y, z] | null, "visible": bool (optional)}]:
               world positions in glTF's frame (metres, +Y up; the test converts Blender's Z-up back with
               glTF (x, y, z) = Blender (x, z, -y)). A node that is a bone is checked at its head
               (armature.matrix_world @ pose_bone.head); any other node at its object's world translation.
               "visible" (marker nodes): true means world scale 1, false scale 0 (the STEP scale channel).
               Each position is checked twice: with the take's Action active, and with no active Action so
               that only the episode strips play (only where a strip of that object covers the frame).
  tolerance_m  number, optional (default 1e-4): allowed distance, metres.
A .usda (the same take and annotation, written by mocapseg) is checked against the same EXPECT file for
what USD carries: rate, range, bones, timeline markers (activities, episodes when asked) and pose markers
of bones; USD has no clips, so no actions or strips are expected, and positions are not checked.
Example (scripts/blender/make_fixtures.py writes complete ones):
  {"schema": "mocapseg-blender-expect/1", "rate": 120.0, "frame_end": 239, "bones": 4,
   "actions": ["take", "0:walk", "0:walk", "1:turn"],
   "markers": [{"name": "Hips|1", "frame": 24}],
   "strips": [{"name": "0:walk", "frame_start": 24, "frame_end": 95}],
   "positions": [{"node": "Neck", "frame": 50, "position": [0.0877, 1.3826, 0.1040]}],
   "tolerance_m": 1e-4}
"""

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))


def _extension_zip(argv):
    """The --extension ZIP argument, read before bpy is imported (argparse reads it again in main)."""
    for i, a in enumerate(argv):
        if a == "--extension" and i + 1 < len(argv):
            return argv[i + 1]
        if a.startswith("--extension="):
            return a.split("=", 1)[1]
    return None


EXTENSION_ZIP = _extension_zip(sys.argv[1:])
if EXTENSION_ZIP is None:
    sys.path.insert(0, os.path.join(HERE, "blender"))
else:
    # Blender reads its user directory once, when bpy is imported: a throw-away one, so that nothing is
    # installed for the user (removed at exit).
    import atexit

    USER_DIR = tempfile.mkdtemp(prefix="mocapseg-blender-user-")
    atexit.register(shutil.rmtree, USER_DIR, ignore_errors=True)
    os.environ["BLENDER_USER_RESOURCES"] = USER_DIR

import bpy  # noqa: E402

if EXTENSION_ZIP is None:
    import mocapseg_import  # noqa: E402
else:
    mocapseg_import = None  # the installed extension's module, set by install_extension()

SUFFIX = re.compile(r"\.\d{3}$")


def cut(name, limit=63):
    """Blender keeps at most 63 UTF-8 bytes of a name (actions, markers, strips)."""
    b = name.encode("utf-8")[:limit]
    return b.decode("utf-8", errors="ignore")


class Checker:
    def __init__(self, quiet):
        self.quiet = quiet
        self.checks = 0
        self.failures = []
        self.max_err = 0.0
        self.max_err_strips = 0.0

    def check(self, ok, what):
        self.checks += 1
        if not ok:
            self.failures.append(what)
            print("FAIL: " + what)
        return ok


def to_gltf(v):
    return (v[0], v[2], -v[1])


def world_position(result, node):
    """(position in glTF frame, world scale magnitude or None, owning object) of a bone head or object."""
    for name in result["armatures"]:
        arm = bpy.data.objects[name]
        pb = arm.pose.bones.get(node)
        if pb is not None:
            return to_gltf(arm.matrix_world @ pb.head), None, arm
    obj = bpy.data.objects.get(node)
    if obj is None or obj.name not in result["objects"]:
        return None, None, None
    scale = obj.matrix_world.to_3x3().col
    return to_gltf(obj.matrix_world.translation), max(c.length for c in scale), obj


def episode_strips(obj):
    ad = obj.animation_data
    if ad is None:
        return []
    return [s for t in ad.nla_tracks if t.name.startswith(mocapseg_import.EPISODE_TRACK) for s in t.strips]


def check_rate(scene, rate, c, tag):
    got_rate = scene.render.fps / scene.render.fps_base
    c.check(scene.render.fps == max(1, min(32767, int(math.floor(rate + 0.5))))
            and abs(got_rate - rate) <= 1e-6 * rate,
            "%s: scene rate %r (fps %d / %r), expected fps %d and %r" % (
                tag, got_rate, scene.render.fps, scene.render.fps_base, round(rate), rate))


def wanted_markers(expect, episode_markers):
    return sorted((m["frame"], cut(m["name"])) for m in expect["markers"]
                  if m.get("kind") != "episode" or episode_markers)


def check_pose_markers(expect, r, c, tag, contact_markers):
    """Every expected pose marker on its owner's take action, and nothing else there (contact and lift
    markers only if `contact_markers`)."""
    if "pose_markers" not in expect:
        return
    wanted = [p for p in expect["pose_markers"]
              if contact_markers or p.get("kind") not in ("contact", "lift")]
    by_action = {}
    for p in wanted:
        obj = None
        for name in r["armatures"]:
            if p["owner"] in bpy.data.objects[name].data.bones:
                obj = bpy.data.objects[name]
        if obj is None:
            obj = bpy.data.objects.get(p["owner"])
        ad = obj.animation_data if obj is not None else None
        if not c.check(ad is not None and ad.action is not None,
                       "%s: pose marker owner %r has no action" % (tag, p["owner"])):
            continue
        by_action.setdefault(ad.action.name, set()).add((p["frame"], cut(p["name"])))
    for action_name, want in by_action.items():
        have = {(m.frame, m.name) for m in bpy.data.actions[action_name].pose_markers}
        c.check(have == want, "%s: action %r: pose markers %s, expected %s (missing %s, extra %s)"
                % (tag, action_name, len(have), len(want), sorted(want - have)[:5], sorted(have - want)[:5]))
    c.check(len(r.get("pose_markers", [])) >= len(wanted),
            "%s: %d pose markers reported, expected at least %d"
            % (tag, len(r.get("pose_markers", [])), len(wanted)))
    # The report names the object (the armature for a bone's body, whose bone is the body's name).
    owner = lambda p: p["body"] if p["owner"] in r["armatures"] else p["owner"]  # noqa: E731
    for kind in ("contact", "lift"):
        want = {(p["owner"], p["name"], p["frame"]) for p in wanted if p.get("kind") == kind}
        have = {(owner(p), p["name"], p["frame"]) for p in r.get("pose_markers", []) if p.get("kind") == kind}
        c.check(have == want, "%s: %d %s pose markers reported, expected %d (missing %s, extra %s)"
                % (tag, len(have), kind, len(want), sorted(want - have)[:3], sorted(have - want)[:3]))
    timeline = {m.name for m in bpy.context.scene.timeline_markers}
    stray = [p["name"] for p in wanted if cut(p["name"]) in timeline]
    c.check(not stray, "%s: segment boundaries on the scene timeline: %s" % (tag, stray[:5]))


def excluded(path, patterns):
    """Whether a zip member matches one of the manifest's paths_exclude_pattern entries (gitignore style, the
    forms the manifest uses: "dir/" matches a directory anywhere, a leading "/" anchors at the root, a
    pattern without "/" matches a name anywhere)."""
    import fnmatch

    parts = path.split("/")
    for p in patterns:
        if p.endswith("/"):
            if any(fnmatch.fnmatch(d, p[:-1]) for d in parts[:-1]):
                return True
        elif p.startswith("/"):
            if fnmatch.fnmatch(parts[0], p[1:]):
                return True
        elif any(fnmatch.fnmatch(d, p) for d in parts):
            return True
    return False


def install_extension(zip_path, c):
    """Installs and enables the extension zip as Preferences > Get Extensions > Install from Disk does, into
    the temporary user directory; returns the installed add-on's module (None if the install failed)."""
    import importlib
    import tomllib
    import zipfile

    with open(os.path.join(HERE, "blender", "blender_manifest.toml"), "rb") as fh:
        manifest = tomllib.load(fh)
    patterns = manifest.get("build", {}).get("paths_exclude_pattern", [])
    with zipfile.ZipFile(zip_path) as z:
        names = z.namelist()
    c.check("blender_manifest.toml" in names and "__init__.py" in names and "mocapseg_import.py" in names,
            "extension: %s lacks the manifest, __init__.py or mocapseg_import.py: %s" % (zip_path, names))
    bad = [n for n in names if excluded(n, patterns)]
    c.check(not bad, "extension: %s holds files the manifest excludes (%s): %s" % (zip_path, patterns, bad))
    r = bpy.ops.extensions.package_install_files(filepath=os.path.abspath(zip_path), repo="user_default",
                                                 enable_on_install=True)
    if not c.check(r == {"FINISHED"}, "extension: package_install_files(%s) returned %s" % (zip_path, r)):
        return None
    if not c.check(hasattr(bpy.types, "IMPORT_SCENE_OT_mocapseg_gltf"),
                   "extension: installed and enabled, but its operator is not registered"):
        return None
    module = importlib.import_module("bl_ext.user_default.%s.mocapseg_import" % manifest["id"])
    c.check(os.path.realpath(module.__file__).startswith(os.path.realpath(USER_DIR)),
            "extension: the add-on runs from %s, not from the installed copy" % module.__file__)
    return module


def reset_scene():
    """An empty scene. With the extension installed, reading the factory settings would also reset the
    preferences, and so disable it: the empty home file (factory startup: the user directory is empty)."""
    if EXTENSION_ZIP is None:
        bpy.ops.wm.read_factory_settings(use_empty=True)
    else:
        bpy.ops.wm.read_homefile(use_empty=True)


def import_file(path, **options):
    """Imports with the annotation: import_annotated() from the source tree, or, with --extension, the
    installed extension's operator (the dict its last run made: mocapseg_import.last_import)."""
    if EXTENSION_ZIP is None:
        return mocapseg_import.import_annotated(path, **options)
    mocapseg_import.last_import = None
    res = bpy.ops.import_scene.mocapseg_gltf(filepath=os.path.abspath(path), **options)
    if res != {"FINISHED"} or mocapseg_import.last_import is None:
        raise RuntimeError("import_scene.mocapseg_gltf(%s) returned %s" % (path, res))
    return mocapseg_import.last_import


def check_usd_file(usda, expect, c, tag, episode_markers):
    """A .usda through bpy.ops.wm.usd_import and the script: what USD carries (see the module doc)."""
    reset_scene()
    r = import_file(usda, episode_markers=episode_markers, contact_markers=episode_markers)
    scene = bpy.context.scene
    for w in r["warnings"]:
        print("%s: warning: %s" % (tag, w))
    check_rate(scene, expect["rate"], c, tag)
    c.check((scene.frame_start, scene.frame_end) == (0, expect["frame_end"]),
            "%s: scene range %d..%d, expected 0..%d"
            % (tag, scene.frame_start, scene.frame_end, expect["frame_end"]))
    if expect["bones"]:
        c.check(len(r["armatures"]) == 1, "%s: %d armatures, expected 1" % (tag, len(r["armatures"])))
    have = sorted((m.frame, m.name) for m in scene.timeline_markers)
    # USD carries the annotation, not the glTF's markers: activities, episodes (an option) and the
    # detected gait events of its `gait_events`; the lab's events are in the layer's `events` only
    want = sorted((m["frame"], cut(m["name"])) for m in expect["markers"]
                  if m.get("kind") == "activity" or (m.get("kind") == "episode" and episode_markers)
                  or (m.get("kind") == "event" and m.get("detected")))
    c.check(have == want, "%s: markers %s, expected %s" % (tag, have[:6], want[:6]))
    if expect["bones"]:
        check_pose_markers(expect, r, c, tag, contact_markers=episode_markers)
    return 0


def check_file(glb, expect, heuristic, c, tag):
    reset_scene()
    episode_markers = heuristic == "BLENDER"
    contact_markers = heuristic != "FORTUNE"
    options = {} if contact_markers else {"contact_markers": False}  # on by default: the default is held too
    r = import_file(glb, bone_heuristic=heuristic, episode_markers=episode_markers, **options)
    scene = bpy.context.scene
    tol = expect.get("tolerance_m", 1e-4)
    for w in r["warnings"]:
        print("%s: warning: %s" % (tag, w))

    rate = expect["rate"]
    check_rate(scene, rate, c, tag)
    c.check((scene.frame_start, scene.frame_end) == (0, expect["frame_end"]),
            "%s: scene range %d..%d, expected 0..%d"
            % (tag, scene.frame_start, scene.frame_end, expect["frame_end"]))

    # Armature and bones.
    bones = expect["bones"]
    arms = r["armatures"]
    if bones:
        if c.check(len(arms) == 1, "%s: %d armatures, expected 1" % (tag, len(arms))):
            n = len(bpy.data.objects[arms[0]].data.bones)
            c.check(n == bones, "%s: %d bones, expected %d" % (tag, n, bones))
    else:
        c.check(not arms, "%s: armatures %s in a take without a skeleton" % (tag, arms))
    for name in expect.get("objects", []):
        c.check(name in r["objects"], "%s: no object %r (have %s)" % (tag, name, r["objects"]))

    # Actions: one per glTF animation, in order.
    got = r["actions"]
    c.check(None not in got and len(set(got)) == len(got),
            "%s: actions %s: every animation needs its own action" % (tag, got))
    stripped = [SUFFIX.sub("", a) if a else None for a in got]
    want_actions = [cut(a) for a in expect["actions"]]
    c.check(stripped == want_actions, "%s: actions %s, expected %s" % (tag, got, expect["actions"]))
    for a in got:
        c.check(a is not None and bpy.data.actions.get(a) is not None, "%s: action %r missing" % (tag, a))

    # Timeline markers.
    have = sorted((m.frame, m.name) for m in scene.timeline_markers)
    want = wanted_markers(expect, episode_markers)
    c.check(have == want, "%s: markers %s, expected %s" % (tag, have, want))
    check_pose_markers(expect, r, c, tag, contact_markers)

    # Episode strips, on every object that carries episodes.
    carriers = [bpy.data.objects[n] for n in r["objects"] if episode_strips(bpy.data.objects[n])]
    if expect["strips"]:
        c.check(bool(carriers), "%s: no object has a %r track" % (tag, mocapseg_import.EPISODE_TRACK))
        if bones and arms:
            c.check([o.name for o in carriers] == arms, "%s: episode strips on %s, expected on the armature"
                    " %s" % (tag, [o.name for o in carriers], arms))
    for obj in carriers:
        strips = episode_strips(obj)
        c.check(len(strips) == len(expect["strips"]),
                "%s: %s has %d episode strips, expected %d"
                % (tag, obj.name, len(strips), len(expect["strips"])))
        for e in expect["strips"]:
            at = " @%d" % e["frame_start"]
            pat = re.compile(r"^%s(\.\d{3})?$" % re.escape(cut(e["name"], 63 - len(at)) + at))
            found = [s for s in strips if pat.match(s.name)]
            if c.check(len(found) == 1, "%s: %s: strip %r @%d not found (have %s)"
                       % (tag, obj.name, e["name"], e["frame_start"], [s.name for s in strips])):
                s = found[0]
                spans = (abs(s.frame_start - e["frame_start"]) <= 1e-3
                         and abs(s.frame_end - e["frame_end"]) <= 1e-3)
                c.check(spans, "%s: %s: strip %r spans %.4f..%.4f, expected %d..%d"
                        % (tag, obj.name, s.name, s.frame_start, s.frame_end, e["frame_start"],
                           e["frame_end"]))
                c.check(s.action is not None and SUFFIX.sub("", s.action.name) == cut(e["name"])
                        and s.action.name in got[1:],
                        "%s: %s: strip %r plays %r, not a clip action of %r"
                        % (tag, obj.name, s.name, s.action and s.action.name, e["name"]))
                c.check(not s.mute and s.extrapolation == "NOTHING",
                        "%s: %s: strip %r is muted or extrapolates (%s)"
                        % (tag, obj.name, s.name, s.extrapolation))

    # World positions with the take active, then with only the episode strips playing.
    def compare(entries, label, strips_only):
        for p in entries:
            scene.frame_set(p["frame"])
            pos, scale, obj = world_position(r, p["node"])
            if not c.check(pos is not None,
                           "%s: node %r is neither a bone nor an imported object" % (tag, p["node"])):
                continue
            if p.get("position") is not None:
                err = math.dist(pos, p["position"])
                if strips_only:
                    c.max_err_strips = max(c.max_err_strips, err)
                else:
                    c.max_err = max(c.max_err, err)
                c.check(err <= tol, "%s: %s %r at frame %d: %s, expected %s (%.3g m off)"
                        % (tag, label, p["node"], p["frame"], [round(v, 6) for v in pos], p["position"], err))
            if "visible" in p and not strips_only:
                if c.check(scale is not None, "%s: %r has visibility but is a bone" % (tag, p["node"])):
                    want_s = 1.0 if p["visible"] else 0.0
                    c.check(abs(scale - want_s) < 1e-6, "%s: %r at frame %d: world scale %g, expected %g"
                            % (tag, p["node"], p["frame"], scale, want_s))

    compare(expect["positions"], "take", False)
    covered = []
    for p in expect["positions"]:
        _, _, obj = world_position(r, p["node"])
        if obj is not None and any(s.frame_start <= p["frame"] <= s.frame_end for s in episode_strips(obj)):
            covered.append(p)
    for name in r["objects"]:
        ad = bpy.data.objects[name].animation_data
        if ad is not None:
            ad.action = None
    compare(covered, "strips only", True)
    return len(covered)


def check_library(lib_dir, c, names):
    """A library's exports (`library build --to glb`) through the installed operator: every activity of
    every exported take, read from DIR/library.json (not from the file), is a timeline marker and an NLA
    strip named after its motion at its start frame, and every motion named in NAMES (motion name ->
    input it was tied to) reaches the strips of that take. Returns the number of takes imported."""
    with open(os.path.join(lib_dir, "library.json")) as fh:
        lib = json.load(fh)
    motions = {m["id"]: m for m in lib["motions"]}
    imported = 0
    for take in lib["takes"]:
        out = take.get("output")
        if take["status"] != "ok" or not out or not out.endswith(".glb"):
            continue
        tag = "library %s" % out
        reset_scene()
        r = import_file(os.path.join(lib_dir, out))
        imported += 1
        markers = [(m.frame, m.name) for m in bpy.context.scene.timeline_markers]
        strips = [s.name for o in bpy.data.objects for s in episode_strips(o)]
        c.check(take["activities"], "%s: the take has no activities to check" % tag)
        for a in take["activities"]:
            m = motions.get(a["motion"])
            if not c.check(m is not None, "%s: activity at %d names motion %r, not in the library"
                           % (tag, a["start"], a["motion"])):
                continue
            want = m["name"]
            c.check(a["label"] == want, "%s: activity at %d labelled %r, its motion is named %r"
                    % (tag, a["start"], a["label"], want))
            # a motion that recurs in one take gets ' #2', ' #3' on its second and later clips (the name cut
            # to leave room, GltfDocument's rule); a strip is that clip name and ' @start', cut alike
            clips = [cut(want)] + [cut(want, 63 - len(" #%d" % k)) + " #%d" % k for k in range(2, 100)]
            at = " @%d" % a["start"]
            c.check(any(f == a["start"] and n in clips for f, n in markers),
                    "%s: no timeline marker %r at frame %d (markers %s)" % (tag, want, a["start"], markers[:8]))
            c.check(any(cut(n, 63 - len(at)) + at in strips for n in clips),
                    "%s: no NLA strip for motion %r at frame %d (strips %s)" % (tag, want, a["start"], strips[:8]))
        for name, source in names.items():
            if take["input"] == source:
                c.check(any(s.startswith(cut(name, 40)) for s in strips),
                        "%s: the motion named %r by --names is not a strip (strips %s)" % (tag, name, strips[:8]))
        for w in r["warnings"]:
            print("%s: warning: %s" % (tag, w))
    c.check(imported > 0, "library %s: no take was exported as GLB" % lib_dir)
    return imported


def check_units(c):
    """The importer's pure helpers, against values worked out by hand."""
    import struct

    f32 = lambda x: struct.unpack("<f", struct.pack("<f", x))[0]  # noqa: E731
    fr = mocapseg_import.fps_representation
    c.check(fr(120.0) == (120, 1.0), "fps_representation(120) = %s, expected (120, 1.0)" % (fr(120.0),))
    # A BVH "Frame Time: 0.008333" (120.0048 Hz) reads as 120 fps, as Blender's BVH importer makes it.
    fps, base = fr(1 / 0.008333)
    c.check(fps == 120 and abs(base - 120 * 0.008333) < 1e-7,
            "fps_representation(120.0048) = %s, expected (120, 0.99996)" % ((fps, base),))
    c.check(fr(0.5) == (1, 2.0), "fps_representation(0.5) = %s, expected (1, 2.0)" % (fr(0.5),))
    rates = (24.0, 100.0, 1000.0, 250.0, 60000 / 1001, 30000 / 1001, 24000 / 1001, 29.97, 59.94, 120.005,
             100000.0, 1 / 0.008333)
    for rate in rates:
        fps, base = fr(rate)
        c.check(fps == min(32767, round(rate)) and f32(base) == base and abs(fps / base - rate) <= 1e-6 * rate,
                "fps_representation(%r) = %s: not Blender's BVH-importer rate" % (rate, (fps, base)))
    c.check(mocapseg_import.pose_marker_name("LeftKnee", "3 LeftKnee swings back") == "3 LeftKnee swings back"
            and mocapseg_import.pose_marker_name("pelvis", "2 s4") == "pelvis 2 s4",
            "pose_marker_name: the body's name in front only when the name lacks it")
    cn = mocapseg_import.contact_marker_name
    long_body = "é" * 40  # 80 bytes: cut to 30 characters so that " 12" fits in 63 bytes
    c.check(cn("LeftFoot", "contact", 1) == "LeftFoot contact 1" and cn("", "lift", 2) == "lift 2"
            and cn(long_body, "lift", 12) == "é" * 30 + " 12",
            "contact_marker_name: %r %r" % (cn("LeftFoot", "contact", 1), cn(long_body, "lift", 12)))
    entries = mocapseg_import.contact_entries(
        "RightFoot", [{"start": 0, "end": 30}, {"start": 90, "end": 140}], 140)
    c.check(entries == [("RightFoot contact 1", 0, "contact"), ("RightFoot lift 1", 30, "lift"),
                        ("RightFoot contact 2", 90, "contact")],
            "contact_entries: no lift at the take's end (140 frames): %s" % (entries,))
    with tempfile.TemporaryDirectory() as tmp:
        usda = os.path.join(tmp, "t.usda")
        with open(usda, "w", encoding="utf-8") as fh:
            fh.write('#usda 1.0\n(\n    customLayerData = {\n        dictionary mocapseg = {\n'
                     '            string annotation = "{\\"frames\\": 3, \\"s\\": \\"a\\\\\\\\b\\\\nc\\"}"\n'
                     '        }\n    }\n    timeCodesPerSecond = 120.0048\n)\n\ndef Xform "x"\n{\n}\n')
        rate, doc = mocapseg_import.read_usda_annotation(usda)
        c.check(rate == 120.0048 and doc == {"frames": 3, "s": "a\\b\nc"},
                "read_usda_annotation: %r %r" % (rate, doc))
    anims = {"animations": [{"name": "a"}, {"name": "a"}, {}, {"name": "é" * 40}]}
    names = mocapseg_import.track_names(anims)
    c.check(names == ["a", "a.001", "Anim_2", "é" * 31], "track_names: repeats, unnamed and 63-byte limit")
    c.check(mocapseg_import.frame_of(1.25, 60000 / 1001) == 75 and mocapseg_import.frame_of(0.2, 120.0) == 24,
            "frame_of: 1.25 s at 59.94 Hz is frame 75 (74.925), 0.2 s at 120 Hz frame 24")
    json_chunk = struct.pack("<II", 8, 0x4E4F534A) + b"{}      "
    bad = {
        "short.glb": b"glTF\x02\x00\x00\x00",
        "v1.glb": b"glTF" + struct.pack("<II", 1, 28) + json_chunk,
        "overrun.glb": b"glTF" + struct.pack("<II", 2, 28) + struct.pack("<II", 800, 0x4E4F534A) + b"{}" * 4,
        "bin-first.glb": b"glTF" + struct.pack("<II", 2, 28) + struct.pack("<II", 8, 0x004E4942) + b"{}" * 4,
        "total-past-end.glb": b"glTF" + struct.pack("<II", 2, 9999) + json_chunk,
        "garbage.gltf": b"{not json",
        "array.gltf": b"[1, 2]",
    }
    with tempfile.TemporaryDirectory() as tmp:
        for name, data in bad.items():
            path = os.path.join(tmp, name)
            with open(path, "wb") as fh:
                fh.write(data)
            try:
                mocapseg_import.read_gltf_json(path)
                c.check(False, "read_gltf_json(%s) accepted a broken file" % name)
            except mocapseg_import.MocapsegImportError as e:
                c.check(path in str(e), "read_gltf_json(%s): message %r does not name the file"
                        % (name, str(e)))


def check_addon(glb, c):
    """The add-on path: register() adds the File > Import operator, which imports with the annotation."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    mocapseg_import.register()
    try:
        op = bpy.ops.import_scene.mocapseg_gltf
        c.check(op.get_rna_type().name == "mocapseg glTF (.glb/.gltf)", "add-on: operator label %r"
                % op.get_rna_type().name)
        draws = [f.__name__ for f in getattr(bpy.types.TOPBAR_MT_file_import, "_dyn_ui_initialize")()]
        c.check("_menu" in draws, "add-on: File > Import has no mocapseg entry (%s)" % draws)
        res = op(filepath=glb)
        c.check(res == {"FINISHED"}, "add-on: operator returned %s" % res)
        c.check(len(bpy.context.scene.timeline_markers) > 0, "add-on: operator made no markers")
    finally:
        mocapseg_import.unregister()
    c.check(not hasattr(bpy.types, "IMPORT_SCENE_OT_mocapseg_gltf"), "add-on: unregister left the operator")


EXTENSION_PROBE = r"""
import bpy, sys
r = bpy.ops.extensions.package_install_files(filepath=sys.argv[1], repo="user_default",
                                             enable_on_install=True)
assert r == {"FINISHED"}, r
assert bpy.ops.import_scene.mocapseg_gltf(filepath=sys.argv[2]) == {"FINISHED"}
s = bpy.context.scene
print("EXT", len(s.timeline_markers), s.render.fps / s.render.fps_base)
"""


def check_extension(glb, c):
    """The extension path: the manifest validates and builds, and the built zip installs and runs in a
    Blender whose user directory is a temporary one (so nothing is installed for the user)."""
    cli = os.path.join(bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli", "blender_ext.py")
    src = os.path.join(HERE, "blender")
    with tempfile.TemporaryDirectory(prefix="mocapseg-ext-") as tmp:
        out = subprocess.run([sys.executable, cli, "build", "--source-dir", src, "--output-dir", tmp],
                             capture_output=True, text=True)
        zips = [f for f in os.listdir(tmp) if f.endswith(".zip")]
        if not c.check(out.returncode == 0 and len(zips) == 1,
                       "extension: build failed: %s" % (out.stdout + out.stderr)):
            return
        env = dict(os.environ, BLENDER_USER_RESOURCES=os.path.join(tmp, "user"))
        probe = subprocess.run([sys.executable, "-c", EXTENSION_PROBE, os.path.join(tmp, zips[0]), glb],
                               capture_output=True, text=True, env=env)
        line = [ln for ln in probe.stdout.splitlines() if ln.startswith("EXT ")]
        c.check(probe.returncode == 0 and len(line) == 1 and int(line[0].split()[1]) > 0,
                "extension: install/run failed: %s" % (probe.stdout[-2000:] + probe.stderr[-2000:]))


def main():
    global mocapseg_import
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("pairs", nargs="*", help="FILE.glb EXPECT.json ...")
    ap.add_argument("--fixtures", action="store_true")
    ap.add_argument("--extension", metavar="ZIP", help="install ZIP and import through its operator")
    ap.add_argument("--heuristics", help="default: all of mocapseg_import.HEURISTICS")
    ap.add_argument("--quiet", action="store_true")
    ap.add_argument("--library", metavar="DIR", help="also import DIR's exports (library build --to glb) and "
                    "check their clips are named after their motions")
    ap.add_argument("--names", metavar="FILE", help="the --names FILE DIR was built with (NAME<TAB>INPUT)")
    args = ap.parse_args()
    if args.extension and (args.fixtures or not args.pairs):
        ap.error("--extension takes FILE EXPECT pairs, not --fixtures (which tests the source tree's add-on)")
    if len(args.pairs) % 2:
        ap.error("arguments must be FILE.glb EXPECT.json pairs")
    pairs = list(zip(args.pairs[0::2], args.pairs[1::2]))
    tmp = None
    if args.fixtures or not pairs:
        import make_fixtures

        tmp = tempfile.mkdtemp(prefix="mocapseg-blender-")
        pairs += make_fixtures.make_all(tmp)

    c = Checker(args.quiet)
    t_all = time.perf_counter()
    if EXTENSION_ZIP is not None:
        try:
            mocapseg_import = install_extension(EXTENSION_ZIP, c)
        except Exception as e:  # a broken zip is a failed check with its message, not a traceback
            c.check(False, "extension: %s: %s" % (EXTENSION_ZIP, e))
        if mocapseg_import is None:
            print("test_blender: FAILED (%d): the extension did not install" % len(c.failures))
            return 1
    heuristics = [h.strip().upper() for h in (args.heuristics or ",".join(mocapseg_import.HEURISTICS)).split(",")
                  if h.strip()]
    timings = []
    check_units(c)
    try:
        for glb, ep in pairs:
            with open(ep) as fh:
                expect = json.load(fh)
            if expect.get("schema") != "mocapseg-blender-expect/1":
                c.check(False, "%s: schema %r, expected mocapseg-blender-expect/1"
                        % (ep, expect.get("schema")))
                continue
            if glb.lower().endswith(".usda"):
                for episode_markers in (False, True):
                    tag = "%s [usd%s]" % (os.path.basename(glb), ", episode markers" if episode_markers else "")
                    before = c.checks, len(c.failures)
                    t0 = time.perf_counter()
                    check_usd_file(glb, expect, c, tag, episode_markers)
                    timings.append(time.perf_counter() - t0)
                    if not args.quiet:
                        print("%s: %d checks, %d failed, %.2f s"
                              % (tag, c.checks - before[0], len(c.failures) - before[1], timings[-1]))
                continue
            for h in heuristics:
                tag = "%s [%s]" % (os.path.basename(glb), h)
                before = c.checks, len(c.failures)
                t0 = time.perf_counter()
                covered = check_file(glb, expect, h, c, tag)
                timings.append(time.perf_counter() - t0)
                if not args.quiet:
                    print("%s: %d checks, %d failed, %d strip-only positions, %.2f s"
                          % (tag, c.checks - before[0], len(c.failures) - before[1], covered, timings[-1]))
        extra = ""
        if args.library:
            names = {}
            if args.names:
                with open(args.names) as fh:
                    for line in fh:
                        if "\t" in line and not line.startswith("#"):
                            n, source = line.rstrip("\n").split("\t", 1)
                            names[n] = source.rsplit(":", 1)[0] if ":" in source and source.rsplit(":", 1)[1][:1].isdigit() else source
            t0 = time.perf_counter()
            n = check_library(args.library, c, names)
            extra += ", library %d takes %.1f s" % (n, time.perf_counter() - t0)
        if tmp is not None:
            t0 = time.perf_counter()
            check_addon(pairs[0][0], c)
            check_extension(pairs[0][0], c)
            extra += ", add-on + extension %.1f s" % (time.perf_counter() - t0)
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    total = time.perf_counter() - t_all
    status = "OK" if not c.failures else "FAILED (%d)" % len(c.failures)
    print("test_blender: %s: %d files x %d bone heuristics, %d checks, max position error %.2g m "
          "(strips only %.2g m), import+checks %.2f s/file%s, total %.1f s (Blender %s)"
          % (status, len(pairs), len(heuristics), c.checks, c.max_err, c.max_err_strips,
             sum(timings) / max(1, len(timings)), extra, total, bpy.app.version_string))
    return 0 if not c.failures else 1


if __name__ == "__main__":
    sys.exit(main())
