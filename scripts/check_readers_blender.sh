#!/usr/bin/env bash
# Our FBX and glTF readers against real Blender (bpy 5.0.1, .venv-blender from `scripts/setup.sh --blender`):
# every FBX in ../shared/data/fbx that Blender imports (binary 7100+), each animation stack, joint world
# positions at every frame; and a GLB that Blender's glTF exporter writes from samples/xia_angry_13_000.bvh,
# read by our glTF reader and compared with our BVH reader's forward kinematics. Tolerance 0.5 mm: the CMU
# FBX has key reduction and 1-tick key jitter, which Blender's importer bakes onto its own frames (worst
# 0.2 mm there; the other takes agree within 2e-6 m). Prints one line per take and the summary line.
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
py=.venv-blender/bin/python
if [ ! -x "$py" ]; then
  echo "check_readers_blender: $py is missing: run scripts/setup.sh --blender" >&2
  exit 2
fi
cargo build --release --quiet --example bvh_positions
fbx=()
if [ -d ../shared/data/fbx ]; then
  fbx=(../shared/data/fbx/*.fbx)
else
  echo "check_readers_blender: ../shared/data/fbx absent: the Blender-written GLB only"
fi
status=0
"$py" scripts/check_readers_blender.py --bin target/release/examples/bvh_positions --tolerance 5e-4 \
  --fbx "${fbx[@]}" --bvh-to-glb samples/xia_angry_13_000.bvh 2>/dev/null | grep -E ' frames, worst |: skipped: |^readers vs' || status=$?
printf 'check_readers_blender: %s in %d s\n' "$([ "$status" = 0 ] && echo OK || echo FAILED)" "$((SECONDS - start))"
exit "$status"
