#!/usr/bin/env bash
# Benchmark: throughput of `mocapseg batch` over every capture file of ../shared/data that mocapseg reads
# (.bvh, .c3d, .trc, .amc with its .asf), against Blender 5.0.1 (bpy: BVH import + glTF export) looping over
# the BVH files, all in this one run. Prints a table of files/s and MB/s (input bytes), medians of RUNS runs
# (whole runs, wall clock), and the ratios. Files/s counts every file tried (the outcome column says
# how many each converted).
#
# mocapseg: `batch --to glb --force` into a fresh folder, `--jobs 1` and `--jobs 2`, plain conversion and
# `--episodes`; over all files, and over the BVH files alone (the like-for-like row for Blender).
# Blender, two ways over the BVH files, both wall clock of the whole loop:
#   - per file: one `python -c` (bpy) process per file, as a user's shell loop does: start-up included;
#   - one process: one bpy process importing and exporting every file in turn (factory settings reset
#     between files), start-up included once.
# Not part of scripts/test.sh (a benchmark). Needs .venv-blender (scripts/setup.sh --blender).
# Usage: scripts/throughput.sh [RUNS] [BLENDER_RUNS]   (defaults 3 and 3)
set -euo pipefail
cd "$(dirname "$0")/.."
runs=${1:-3}
bruns=${2:-3}
data=../shared/data
[ -d "$data" ] || { echo "throughput: $data missing"; exit 1; }
[ -x .venv-blender/bin/python ] || { echo "throughput: .venv-blender missing: run scripts/setup.sh --blender"; exit 1; }
cargo build --release --quiet --bin mocapseg
work=target/bench/throughput
rm -rf "$work"
mkdir -p "$work"
python3 - "$data" "$work" "$runs" "$bruns" <<'PY'
import os, shutil, statistics, subprocess, sys, time
data, work, runs, bruns = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
EXTS = ('.bvh', '.c3d', '.trc', '.amc')
files = sorted(os.path.join(d, f) for d, _, fs in os.walk(data) for f in fs if f.lower().endswith(EXTS))
bvh = [f for f in files if f.lower().endswith('.bvh')]
def size(paths):
    # An AMC is read with the ASF beside it (its name a prefix of the AMC's): both count as input.
    total = sum(os.path.getsize(p) for p in paths)
    for p in paths:
        if p.lower().endswith('.amc'):
            d = os.path.dirname(p)
            asfs = [a for a in os.listdir(d) if a.lower().endswith('.asf') and os.path.basename(p).startswith(a[:-4])]
            total += max((os.path.getsize(os.path.join(d, a)) for a in asfs), default=0)
    return total
all_bytes, bvh_bytes = size(files), size(bvh)

def timed(cmd):
    t0 = time.perf_counter()
    r = subprocess.run(cmd, capture_output=True, text=True)
    dt = time.perf_counter() - t0
    return dt, r

def batch(inputs, jobs, episodes, tag):
    times, last = [], ''
    for i in range(runs):
        out = f"{work}/{tag}-{i}"
        shutil.rmtree(out, ignore_errors=True)
        cmd = ["target/release/mocapseg", "batch", *inputs, "-o", out, "--to", "glb", "--jobs", str(jobs), "--force"]
        if episodes:
            cmd.append("--episodes")
        dt, r = timed(cmd)
        if r.returncode not in (0, 1):
            sys.exit(f"throughput: {' '.join(cmd)} exited {r.returncode}: {r.stderr[-500:]}")
        times.append(dt)
        last = [l for l in r.stderr.splitlines() if l.startswith('mocapseg: batch:')][-1:]
        shutil.rmtree(out, ignore_errors=True)
    return statistics.median(times), (last[0].split('batch: ', 1)[1] if last else '')

BLENDER_ONE = """
import sys, bpy
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_anim.bvh(filepath=sys.argv[1], update_scene_fps=True, update_scene_duration=True)
bpy.ops.export_scene.gltf(filepath=sys.argv[2], export_format='GLB', export_animations=True)
"""
BLENDER_ALL = """
import sys, bpy
out, failed = sys.argv[1], 0
for i, path in enumerate(sys.argv[2:]):
    try:
        bpy.ops.wm.read_factory_settings(use_empty=True)
        bpy.ops.import_anim.bvh(filepath=path, update_scene_fps=True, update_scene_duration=True)
        bpy.ops.export_scene.gltf(filepath=f"{out}/{i}.glb", export_format='GLB', export_animations=True)
    except Exception:
        failed += 1
print('FAILED', failed)
"""
PYB = ".venv-blender/bin/python"
# Blender's importer refuses some files (an exception): they are counted, their time stays in the loop's.
def blender_per_file():
    times, failed = [], []
    for _ in range(bruns):
        t0, bad = time.perf_counter(), []
        for i, f in enumerate(bvh):
            r = subprocess.run([PYB, "-c", BLENDER_ONE, f, f"{work}/blender-{i}.glb"], capture_output=True)
            if r.returncode != 0:
                bad.append(os.path.basename(f))
        times.append(time.perf_counter() - t0)
        failed = bad
    return statistics.median(times), failed
def blender_one_process():
    times, failed = [], 0
    for _ in range(bruns):
        t0 = time.perf_counter()
        r = subprocess.run([PYB, "-c", BLENDER_ALL, work, *bvh], check=True, capture_output=True, text=True)
        times.append(time.perf_counter() - t0)
        failed = int([l for l in r.stdout.splitlines() if l.startswith('FAILED')][-1].split()[1])
    return statistics.median(times), failed

# One untimed run first, so that no timed run reads the files from disk.
subprocess.run(["target/release/mocapseg", "batch", *files, "-o", f"{work}/warm-up", "--to", "glb", "--force"],
               capture_output=True)
shutil.rmtree(f"{work}/warm-up", ignore_errors=True)
load = os.getloadavg()
rows = []
for jobs in (1, 2):
    for episodes in (False, True):
        t, s = batch(files, jobs, episodes, f"all-j{jobs}-{int(episodes)}")
        rows.append((f"mocapseg batch, all {len(files)} files, --jobs {jobs}" + (", --episodes" if episodes else ""),
                     len(files), all_bytes, t, s))
        print(f"  {rows[-1][0]}: {t:.3f} s", file=sys.stderr, flush=True)
ours_bvh = {}
for jobs in (1, 2):
    t, s = batch(bvh, jobs, False, f"bvh-j{jobs}")
    ours_bvh[jobs] = t
    rows.append((f"mocapseg batch, {len(bvh)} BVH files, --jobs {jobs}", len(bvh), bvh_bytes, t, s))
    print(f"  {rows[-1][0]}: {t:.3f} s", file=sys.stderr, flush=True)
b_per, b_per_failed = blender_per_file()
rows.append((f"Blender 5.0.1, {len(bvh)} BVH files, one process per file", len(bvh), bvh_bytes, b_per,
             f"{len(bvh) - len(b_per_failed)} converted, {len(b_per_failed)} refused ({', '.join(b_per_failed)})"))
b_one, b_one_failed = blender_one_process()
rows.append((f"Blender 5.0.1, {len(bvh)} BVH files, one process", len(bvh), bvh_bytes, b_one,
             f"{len(bvh) - b_one_failed} converted, {b_one_failed} refused"))
load_after = os.getloadavg()

print(f"throughput: {len(files)} files ({all_bytes / 1e6:.1f} MB) of {data}, {len(bvh)} BVH ({bvh_bytes / 1e6:.1f} MB); "
      f"medians of {runs} runs (Blender {bruns}), wall clock of whole runs; "
      f"load average {load[0]:.2f} before, {load_after[0]:.2f} after, {os.cpu_count()} cores")
w = max(len(r[0]) for r in rows)
print(f"{'run':<{w}}  {'seconds':>8}  {'files/s':>8}  {'MB/s':>7}  last run's outcome")
for name, n, b, t, s in rows:
    print(f"{name:<{w}}  {t:8.3f}  {n / t:8.1f}  {b / 1e6 / t:7.2f}  {s}")
for label, b in (("one process per file", b_per), ("one process", b_one)):
    print(f"ratio: Blender ({label}) / mocapseg --jobs 1 on the BVH files: {b / ours_bvh[1]:.0f}x; "
          f"/ --jobs 2: {b / ours_bvh[2]:.0f}x")
PY
