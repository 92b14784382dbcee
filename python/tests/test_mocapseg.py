"""Tests of the mocapseg Python package (the installed wheel): read() against ezc3d's arrays on the real C3D
files and against the BVH text, segment() and convert() against the command line (target/release/mocapseg,
built by scripts/test.sh before this runs), errors and warnings with the CLI's messages, the shard split
against `mocapseg batch --shard`, and the type stubs against the runtime API.

Run by scripts/test.sh; by hand: .venv/bin/python -m pytest python/tests (with the wheel installed)."""

import ast
import glob
import json
import os
import re
import struct
import subprocess
import warnings

import numpy as np
import pytest

import mocapseg

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SAMPLES = os.path.join(ROOT, "samples")
BVH = os.path.join(SAMPLES, "xia_angry_13_000.bvh")
C3D = os.path.join(SAMPLES, "c3dorg-s03_gait-pig.c3d")
CLI = os.path.join(ROOT, "target", "release", "mocapseg")
SHARED = os.path.join(ROOT, "..", "shared")
SHARED_C3D = sorted(glob.glob(os.path.join(SHARED, "data", "c3d", "*.c3d")))


def cli(*args):
    """Runs the command line; returns (exit code, stdout, stderr)."""
    assert os.path.exists(CLI), "%s is missing: cargo build --release" % CLI
    r = subprocess.run([CLI, *args], capture_output=True, text=True)
    return r.returncode, r.stdout, r.stderr


def cli_error(*args):
    """The CLI's one-line error (after "mocapseg: "), asserting it failed with exactly one such line."""
    code, _, err = cli(*args)
    assert code != 0, "the CLI accepted %s" % (args,)
    lines = [ln for ln in err.splitlines() if not ln.startswith("mocapseg: warning:")]
    assert len(lines) == 1 and lines[0].startswith("mocapseg: "), err
    return code, lines[0][len("mocapseg: "):]


# ---------------------------------------------------------------------------------------------------------
# read() against ezc3d, on every real C3D file.

def from_take_axes(pos, up):
    """Take positions (+Y up) back to the file's axes: the inverse of the reader's up-axis conversion."""
    if up == "z":
        return np.stack([pos[..., 0], -pos[..., 2], pos[..., 1]], axis=-1)
    return pos


def ezc3d_arrays(path):
    import ezc3d

    e = ezc3d.c3d(path)
    p = e["data"]["points"]  # (4, markers, frames), file units and axes
    r = e["data"]["meta_points"]["residuals"]  # (1, markers, frames)
    labels = []
    params = e["parameters"]["POINT"]
    for k in ["LABELS"] + ["LABELS%d" % i for i in range(2, 20)]:
        if k in params:
            labels += [s.strip() for s in params[k]["value"]]
    pos = np.transpose(p[:3], (2, 1, 0)).astype(np.float64)
    events = []
    ev = e["parameters"].get("EVENT", {})
    if "TIMES" in ev and "USED" in ev:
        used = int(np.asarray(ev["USED"]["value"]).ravel()[0])
        times = np.asarray(ev["TIMES"]["value"], dtype=np.float64)
        ev_labels = [s.strip() for s in ev.get("LABELS", {}).get("value", [])]
        for i in range(min(used, times.shape[1] if times.ndim == 2 else 0)):
            events.append((ev_labels[i] if i < len(ev_labels) else "", 60 * times[0, i] + times[1, i]))
    return {
        "pos": pos,
        # ezc3d keeps NaN coordinates stored with a non-negative residual; the Take makes them gaps
        "valid": (r[0].T >= 0) & np.isfinite(pos).all(axis=2),
        "labels": labels[: p.shape[1]],
        "rate": float(e["header"]["points"]["frame_rate"]),
        "frames": p.shape[2],
        "analog": e["data"]["analogs"][0].T.astype(np.float64),
    }


@pytest.mark.parametrize("path", SHARED_C3D, ids=os.path.basename)
def test_read_matches_ezc3d_on_real_c3d(path):
    try:
        theirs = ezc3d_arrays(path)
    except Exception as e:  # noqa: BLE001  ezc3d cannot read MIPS files, nor some damaged ones
        # Not compared: our reader must still answer with a take or one clean error naming the file.
        try:
            take = mocapseg.read(path)
        except mocapseg.MocapsegError as ours:
            assert path in str(ours) and "\n" not in str(ours), str(ours)
        else:
            assert take.frames >= 0 and take.format == "c3d"
        print("%s: ezc3d cannot read it (%s)" % (os.path.basename(path), str(e).splitlines()[0][:80]))
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapseg.MocapsegWarning)
        take = mocapseg.read(path)
    assert take.format == "c3d"
    if theirs["frames"] == 0 and any("holds no parameters" in w for w in take.warnings):
        # ezc3d reads no points from a file without a parameter section; we read the header's (and say so)
        assert take.frames > 0 and take.positions is not None
        print("%s: no parameters: ezc3d reads no frames, we read %d" % (os.path.basename(path), take.frames))
        return
    assert take.frames == theirs["frames"]
    assert abs(take.rate - theirs["rate"]) <= 1e-6 * max(1.0, take.rate)
    worst = 0.0
    if take.positions is not None:
        assert take.marker_labels == theirs["labels"]
        assert take.positions.shape == (take.frames, len(take.marker_labels), 3)
        assert take.positions.dtype == np.float32 and take.valid.dtype == np.bool_
        np.testing.assert_array_equal(take.valid, theirs["valid"])
        assert np.isnan(take.positions[~take.valid]).all(), "a gap must be NaN, never a number"
        src = take.source
        mine = from_take_axes(take.positions.astype(np.float64), src["up_axis"]) / src["metres_per_unit"]
        v = take.valid
        if v.any():
            d = np.abs(mine[v] - theirs["pos"][v])
            tol = 2e-6 * np.abs(theirs["pos"][v]) + 1e-6
            worst = float(d.max())
            assert (d <= tol).all(), "positions differ by up to %.3g (file units)" % worst
    else:
        assert theirs["pos"].shape[1] == 0
    ours_a = take.analog["data"].astype(np.float64) if take.analog is not None else np.zeros((0, 0))
    if ours_a.size or theirs["analog"].size:
        assert ours_a.shape == theirs["analog"].shape
        scale = np.maximum(np.abs(theirs["analog"]).max(axis=0, keepdims=True), 1e-12)
        assert (np.abs(ours_a - theirs["analog"]) <= 2e-6 * scale + 1e-9).all()
    print("%s: %d frames, %d markers, worst position difference %.2g" %
          (os.path.basename(path), take.frames, len(take.marker_labels), worst))


def test_read_c3d_sample_arrays():
    """The shipped sample, always (the real-file test needs ../shared): ezc3d's arrays, events, analog."""
    with pytest.warns(mocapseg.MocapsegWarning, match="c3dorg-s03_gait-pig.c3d"):
        take = mocapseg.read(C3D)
    theirs = ezc3d_arrays(C3D)
    v = take.valid
    np.testing.assert_array_equal(v, theirs["valid"])
    mine = from_take_axes(take.positions.astype(np.float64), take.source["up_axis"])
    np.testing.assert_allclose(mine[v] / take.source["metres_per_unit"], theirs["pos"][v], rtol=2e-6, atol=1e-6)
    assert take.events and all(set(e) == {"label", "context", "time", "description", "origin"}
                               for e in take.events)
    import ezc3d

    e = ezc3d.c3d(C3D)["parameters"]["EVENT"]
    t = np.asarray(e["TIMES"]["value"], dtype=np.float64)
    want = sorted(60 * t[0] + t[1])
    got = sorted(ev["time"] for ev in take.events if ev["origin"] == "parameters")
    np.testing.assert_allclose(got, want, atol=1e-5)
    assert take.analog["data"].shape == theirs["analog"].shape
    assert take.warnings and all("\n" not in w for w in take.warnings)


# ---------------------------------------------------------------------------------------------------------
# read() of a BVH, against its text.

def bvh_text_model(path):
    """Joint names, offsets (file units), frame count and frame time, parsed from the text here."""
    text = open(path).read()
    head, motion = text.split("MOTION", 1)
    names, offsets = [], []
    pending = None
    for line in head.splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] in ("ROOT", "JOINT"):
            pending = w[1]
        elif w[0] == "End":
            pending = "end"
        elif w[0] == "OFFSET" and pending is not None:
            if pending != "end":
                names.append(pending)
                offsets.append([float(x) for x in w[1:4]])
            pending = None
    frames = int(re.search(r"Frames:\s*(\d+)", motion).group(1))
    frame_time = float(re.search(r"Frame Time:\s*([0-9.eE+-]+)", motion).group(1))
    return names, np.array(offsets), frames, frame_time


def test_read_bvh_against_its_text():
    take = mocapseg.read(BVH)
    assert str(take.path) == BVH and "31 joints" in repr(take)
    names, offsets, frames, frame_time = bvh_text_model(BVH)
    assert take.format == "bvh" and take.joint_names == names
    assert take.frames == frames and abs(take.rate - 1.0 / frame_time) < 1e-9 * take.rate
    mpu = take.source["metres_per_unit"]
    np.testing.assert_allclose(take.offsets, offsets * mpu, rtol=1e-12, atol=1e-15)  # BVH is +Y up
    n = len(names)
    assert take.rotations.shape == (frames, n, 4) and take.translations.shape == (frames, n, 3)
    np.testing.assert_allclose(np.linalg.norm(take.rotations, axis=2), 1.0, atol=1e-12)
    parents = take.parents
    assert parents[0] == -1 and all(0 <= parents[j] < j for j in range(1, n))
    assert take.positions is None and take.valid is None and take.marker_labels == []
    # Forward kinematics by hand from the arrays (x, y, z, w quaternions) equals joint_positions().
    world = take.joint_positions()
    f = frames // 2

    def rotate(q, v):
        x, y, z, w = q
        u = np.array([x, y, z])
        return v + 2.0 * np.cross(u, np.cross(u, v) + w * v)

    def compose(a, b):
        ax, ay, az, aw = a
        bx, by, bz, bw = b
        return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                         aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])

    rot, pos = [None] * n, [None] * n
    for j in range(n):
        q, t = take.rotations[f, j], take.translations[f, j]
        p = parents[j]
        rot[j], pos[j] = (q, t) if p < 0 else (compose(rot[p], q), pos[p] + rotate(rot[p], t))
    np.testing.assert_allclose(np.array(pos), world[f], atol=1e-9)


def test_read_options_are_the_clis():
    base = mocapseg.read(BVH)
    half = mocapseg.read(BVH, fps=base.rate / 2, scale=2.0)
    assert abs(half.rate - base.rate / 2) < 1e-9
    assert abs((half.frames - 1) / half.rate - base.duration) <= 1.0 / half.rate
    np.testing.assert_allclose(half.offsets, 2.0 * base.offsets)
    cm = mocapseg.read(BVH, bvh_unit="cm")
    assert cm.source["metres_per_unit"] == 0.01 and cm.source["unit_origin"] == "option"


def test_a_take_pickles_as_its_path_and_reading_options():
    import pickle

    take = mocapseg.read(BVH, fps=60.0, scale=2.0)
    back = pickle.loads(pickle.dumps(take))
    assert isinstance(back, mocapseg.Take) and back.rate == take.rate and back.frames == take.frames
    np.testing.assert_array_equal(back.rotations, take.rotations)
    np.testing.assert_array_equal(back.offsets, take.offsets)


# ---------------------------------------------------------------------------------------------------------
# segment() and convert() against the command line.

@pytest.mark.parametrize("path,flags,options", [
    (BVH, ["--segments", "5"], {"segments": 5}),
    (C3D, ["--episodes", "--bodies", "plug-in-gait"], {"episodes": True, "bodies": "plug-in-gait"}),
    (BVH, ["--max-error", "0.05", "--body", "LeftArm", "--body", "RightArm"],
     {"max_error": 0.05, "body": ["LeftArm", "RightArm"]}),
], ids=["bvh-segments", "c3d-episodes-plug-in-gait", "bvh-max-error-bodies"])
def test_segment_equals_cli_json(path, flags, options):
    code, out, _ = cli("segment", path, "--json", *flags)
    assert code == 0
    want = json.loads(out)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mocapseg.MocapsegWarning)
        from_path = mocapseg.segment(path, **options)
        from_take = mocapseg.segment(mocapseg.read(path), **options)
    assert from_path == want
    assert from_take == want
    assert want["bodies"] and any(b["segments"] for b in want["bodies"])


def test_segment_warnings_are_the_clis():
    code, _, err = cli("segment", BVH, "--segments", "4")
    assert code == 0
    want = [ln[len("mocapseg: warning: "):] for ln in err.splitlines() if ln.startswith("mocapseg: warning: ")]
    assert want
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        mocapseg.segment(BVH, segments=4)
    assert [str(w.message) for w in got if w.category is mocapseg.MocapsegWarning] == want


def test_convert_writes_an_annotated_glb(tmp_path):
    out = tmp_path / "take.glb"
    mocapseg.convert(BVH, out, segments=5)
    data = out.read_bytes()
    magic, version, length = struct.unpack("<4sII", data[:12])
    assert magic == b"glTF" and version == 2 and length == len(data)
    chunk_len, chunk_type = struct.unpack("<II", data[12:20])
    assert chunk_type == 0x4E4F534A  # JSON
    doc = json.loads(data[20:20 + chunk_len])
    take = mocapseg.read(BVH)
    nodes = [doc["nodes"][j]["name"] for j in doc["skins"][0]["joints"]]
    assert set(take.joint_names) <= set(nodes)
    assert doc["animations"][0]["extras"]["mocapseg"] == mocapseg.segment(BVH, segments=5)
    # the same bytes as the command line's
    cli_out = tmp_path / "cli.glb"
    assert cli("convert", BVH, "-o", str(cli_out), "--segments", "5")[0] == 0
    assert cli_out.read_bytes() == data
    # from a Take, plain (no analysis): BVH round trip keeps the frame count
    bvh = tmp_path / "back.bvh"
    mocapseg.convert(take, bvh)
    assert mocapseg.read(bvh).frames == take.frames


def test_segment_key_error_gives_each_body_the_clis_keys():
    """segment(..., key_error=D) is `segment --json --key-error D`: every body with its keys, within D."""
    doc = mocapseg.segment(BVH, key_error=0.002)
    code, out, _ = cli("segment", BVH, "--json", "--key-error", "0.002")
    assert code == 0 and doc == json.loads(out)
    assert doc["bodies"] and all(b["keys"]["error"] <= 0.002 and b["keys"]["keys"] >= 2 for b in doc["bodies"])
    assert "keys" not in mocapseg.segment(BVH)["bodies"][0]


def test_convert_key_error_writes_the_clis_sparse_keys(tmp_path):
    """convert(..., key_error=D) is `convert --key-error D`: the same bytes as the command line's for .glb
    and .usda, smaller than the key-per-frame export, and the same usage error for a format that keys
    every frame (nothing written)."""
    for ext in ("glb", "usda"):
        out = tmp_path / f"sparse.{ext}"
        mocapseg.convert(BVH, out, key_error=0.005)
        cli_out = tmp_path / f"cli.{ext}"
        assert cli("convert", BVH, "-o", str(cli_out), "--key-error", "0.005")[0] == 0
        assert out.read_bytes() == cli_out.read_bytes(), ext
        dense = tmp_path / f"dense.{ext}"
        mocapseg.convert(BVH, dense)
        assert len(out.read_bytes()) < len(dense.read_bytes()), ext
    bvh = tmp_path / "out.bvh"
    code, want = cli_error("convert", BVH, "-o", str(bvh), "--key-error", "0.001")
    assert code == 2 and "--key-error" in want
    with pytest.raises(mocapseg.UsageError) as e:
        mocapseg.convert(BVH, bvh, key_error=0.001)
    assert str(e.value) == want and not bvh.exists()


# ---------------------------------------------------------------------------------------------------------
# Errors: the CLI's messages, as exceptions.

def test_malformed_file_raises_with_the_clis_message(tmp_path):
    bad = tmp_path / "truncated.c3d"
    bad.write_bytes(open(C3D, "rb").read()[:700])
    code, want = cli_error("inspect", str(bad))
    assert code == 1 and str(bad) in want
    with pytest.raises(mocapseg.MocapsegError) as e:
        mocapseg.read(bad)
    assert str(e.value) == want and isinstance(e.value, ValueError)
    text = tmp_path / "broken.bvh"
    text.write_text("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n")
    _, want = cli_error("segment", str(text), "--json")
    with pytest.raises(mocapseg.MocapsegError, match=re.escape(want)):
        mocapseg.segment(text)
    assert re.search(r"line \d+", want), want


def test_missing_file_is_an_oserror(tmp_path):
    missing = tmp_path / "none.c3d"
    _, want = cli_error("inspect", str(missing))
    with pytest.raises(OSError) as e:
        mocapseg.read(missing)
    assert isinstance(e.value, mocapseg.MocapsegOSError) and e.value.errno == 2 and str(e.value) == want


def test_bad_options_are_usage_errors_with_the_clis_message(tmp_path):
    for flags, options in [(["--segments", "0"], {"segments": 0}),
                           (["--segments", "3", "--max-error", "1"], {"segments": 3, "max_error": 1.0}),
                           (["--window", "4"], {"window": 4}),
                           (["--model", "bogus"], {"model": "bogus"})]:
        code, want = cli_error("segment", BVH, *flags)
        assert code == 2
        with pytest.raises(mocapseg.UsageError) as e:
            mocapseg.segment(BVH, **options)
        assert str(e.value) == want
    with pytest.raises(TypeError, match="unexpected keyword argument 'no_such_option'"):
        mocapseg.segment(BVH, no_such_option=1)
    with pytest.raises(mocapseg.UsageError, match="--fps applies when reading"):
        mocapseg.segment(mocapseg.read(BVH), fps=30.0)
    # the input is never overwritten
    copy = tmp_path / "in.bvh"
    copy.write_bytes(open(BVH, "rb").read())
    with pytest.raises(mocapseg.MocapsegError, match="refusing to overwrite the input"):
        mocapseg.convert(copy, copy)
    assert copy.read_bytes() == open(BVH, "rb").read()


# ---------------------------------------------------------------------------------------------------------
# The shard split (and the README's Dask example), and the stubs.

def test_shard_is_batchs_split(tmp_path):
    files = sorted(glob.glob(os.path.join(SAMPLES, "*.bvh")) + glob.glob(os.path.join(SAMPLES, "*.c3d")))
    assert len(files) >= 3
    for n in (2, 3):
        for i in range(1, n + 1):
            code, out, _ = cli("batch", SAMPLES, "-o", str(tmp_path / ("%d-%d" % (i, n))), "--shard",
                               "%d/%d" % (i, n), "--json")
            assert code == 0
            done = [os.path.abspath(os.path.join(ROOT, r["input"])) if not os.path.isabs(r["input"])
                    else r["input"] for r in json.loads(out)]
            assert sorted(done) == sorted(os.path.abspath(p) for p in mocapseg.shard(files, i, n))
    assert sum(len(mocapseg.shard(files, i, 3)) for i in (1, 2, 3)) == len(files)
    with pytest.raises(mocapseg.UsageError):
        mocapseg.shard(files, 0, 3)


def test_stubs_ship_and_match_the_runtime_api():
    here = os.path.dirname(mocapseg.__file__)
    assert os.path.exists(os.path.join(here, "py.typed"))
    tree = ast.parse(open(os.path.join(here, "__init__.pyi")).read())
    top = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    assert set(mocapseg.__all__) <= top
    take_stub = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "Take")
    stub_members = {n.name for n in take_stub.body if isinstance(n, ast.FunctionDef)}
    runtime = {m for m in dir(mocapseg.Take) if not m.startswith("_")}
    assert stub_members == runtime
    for fn in ("segment", "convert", "read"):
        stub = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == fn)
        kw = {a.arg for a in stub.args.kwonlyargs}
        command = {"read": "inspect"}.get(fn, fn)
        assert kw == {k.replace("-", "_") for k in mocapseg._kinds(command)}, fn


def test_dask_example_converts_each_shard_as_batch_does(tmp_path):
    """python/examples/dask_shards.py on Dask's LocalCluster (2 worker processes, 3 shards): every sample
    converted once, byte for byte what `mocapseg batch` writes for it."""
    import dask.distributed  # noqa: F401  scripts/requirements-dask.txt
    import sys

    example = os.path.join(ROOT, "python", "examples", "dask_shards.py")
    out = tmp_path / "dask"
    r = subprocess.run([sys.executable, example, SAMPLES, str(out), "--shards", "3", "--workers", "2"],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    results = [json.loads(ln) for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert [x["shard"] for x in results] == ["1/3", "2/3", "3/3"]
    done = [p for x in results for p in x["done"]]
    assert all(not x["failed"] for x in results) and len(done) == len(set(done))
    code, _, _ = cli("batch", SAMPLES, "-o", str(tmp_path / "batch"), "--to", "glb")
    assert code == 0
    made = sorted(os.path.relpath(p, tmp_path / "batch") for p in glob.glob(str(tmp_path / "batch" / "**" / "*.glb"),
                                                                           recursive=True))
    assert sorted(os.path.relpath(p, out) for p in done) == made and made
    for rel in made:
        assert (out / rel).read_bytes() == (tmp_path / "batch" / rel).read_bytes(), rel


def test_dask_library_example_merges_shards_into_the_library_of_one_build(tmp_path):
    """python/examples/dask_library.py on Dask's LocalCluster (2 worker processes, 3 shards): each shard's
    summaries merged give library.json equal to `mocapseg library build` over the same folder."""
    import dask.distributed  # noqa: F401  scripts/requirements-dask.txt
    import sys

    example = os.path.join(ROOT, "python", "examples", "dask_library.py")
    out = tmp_path / "dask-lib"
    env = dict(os.environ, MOCAPSEG_BIN=CLI)
    r = subprocess.run([sys.executable, example, SAMPLES, str(out), "--shards", "3", "--workers", "2"],
                       capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr[-2000:] + r.stdout[-2000:]
    shards = [json.loads(ln) for ln in r.stdout.splitlines() if ln.startswith("{")]
    assert [s["shard"] for s in shards] == ["1/3", "2/3", "3/3"]
    n_samples = len([f for f in os.listdir(SAMPLES) if f.endswith((".bvh", ".c3d"))])
    assert sum(s["takes"] for s in shards) == n_samples
    code, _, err = cli("library", "build", SAMPLES, "-o", str(tmp_path / "single"))
    assert code == 0, err
    with open(out / "library.json") as f:
        merged = json.load(f)
    with open(tmp_path / "single" / "library.json") as f:
        single = json.load(f)
    assert merged == single
    assert len(merged["takes"]) == n_samples and merged["motions"]
