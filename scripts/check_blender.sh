#!/usr/bin/env bash
# Real Blender on mocapseg's own output: builds examples/blender_expect.rs (release), writes an annotated
# GLB (and the same take as .usda) with its EXPECT JSON for two BVH samples (a run, and a 1064-frame walk
# whose feet take turns on the floor) and a C3D sample shipped in samples/, builds the extension zip
# (scripts/build_blender_extension.sh), and has scripts/test_blender.py --extension install and enable that
# zip in Blender (bpy, .venv-blender from `scripts/setup.sh --blender`; a temporary user directory) and
# import every file through the installed add-on's operator, as a user would. It checks the scene rate
# (the BVHs are 120.0048 Hz: fps 120), bone count, actions, timeline markers
# (activities, events, episodes as an option), pose markers (segment boundaries and floor contacts on each
# body's action), activity and episode strips and world positions against the EXPECT files. Then the
# same samples' `--key-error 0.001` GLBs through the extension (scripts/check_blender_keys.py): keyframes per
# F-curve equal to the glTF channel's keys, bone heads and markers within 1 mm of the dense import. Then a
# library of the four samples (library build --to glb --names) whose clips must reach Blender named after
# their motions. Prints test_blender.py's report and a last line with the check's total time; exits non-zero
# on failure.
#   usage: scripts/check_blender.sh [OUT_DIR]   (default: a temporary directory, removed afterwards)
set -euo pipefail
cd "$(dirname "$0")/.."
start=$SECONDS
py=.venv-blender/bin/python
if [ ! -x "$py" ]; then
  echo "check_blender: $py is missing: run scripts/setup.sh --blender" >&2
  exit 2
fi
if [ $# -ge 1 ]; then
  out=$1
  mkdir -p "$out"
else
  out=$(mktemp -d "${TMPDIR:-/tmp}/mocapseg-blender-check.XXXXXX")
  trap 'rm -rf "$out"' EXIT
fi
cargo build --release --quiet --example blender_expect --bin mocapseg
zip=$(bash scripts/build_blender_extension.sh "$out/extension")
pairs=()
for input in samples/xia_angry_13_000.bvh samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh \
  samples/c3dorg-s03_gait-pig.c3d; do
  stem=$(basename "${input%.*}")
  target/release/examples/blender_expect "$input" "$out/$stem.glb" "$out/$stem.expect.json" \
    "$out/$stem.usda" 2>/dev/null
  # Every sample has feet on the floor: without contact pose markers expected, the check would hold none.
  if ! grep -q '"kind": "contact"' "$out/$stem.expect.json"; then
    echo "check_blender: $input: the EXPECT has no contact pose markers to check" >&2
    exit 1
  fi
  pairs+=("$out/$stem.glb" "$out/$stem.expect.json" "$out/$stem.usda" "$out/$stem.expect.json")
done
# A library of the four samples, two motions named by hand: its exports' clips must reach Blender named
# after their motions (issue 22: names reach the exports and Blender).
cargo build --release --quiet --bin mocapseg
printf 'walk\tsamples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh\ntennis serve\tsamples/kt_optitrack_tennis_serve.c3d\n' \
  >"$out/names.tsv"
target/release/mocapseg library build samples/xia_angry_13_000.bvh samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh \
  samples/c3dorg-s03_gait-pig.c3d samples/kt_optitrack_tennis_serve.c3d --names "$out/names.tsv" --to glb \
  -o "$out/library" 2>/dev/null
status=0
"$py" scripts/test_blender.py --quiet --extension "$zip" --library "$out/library" --names "$out/names.tsv" \
  "${pairs[@]}" || status=$?
# Sparse keys (`--key-error 0.001`) through the same extension: scripts/check_blender_keys.py holds every
# F-curve's keyframe count to its glTF channel's and every bone head and marker to 1 mm of the dense import
# at every frame; the same check at a tenth of the bound must fail, so a silent check cannot pass.
keys=()
for input in samples/xia_angry_13_000.bvh samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh \
  samples/c3dorg-s03_gait-pig.c3d; do
  stem=$(basename "${input%.*}")
  target/release/mocapseg convert "$input" -o "$out/$stem.dense.glb" 2>/dev/null
  target/release/mocapseg convert "$input" -o "$out/$stem.keys.glb" --key-error 0.001 2>/dev/null
  keys+=("$out/$stem.dense.glb" "$out/$stem.keys.glb")
done
"$py" scripts/check_blender_keys.py --extension "$zip" --bound 0.001 "${keys[@]}" > "$out/keys.log" 2>&1 || status=1
grep -E '^(FAIL|check_blender_keys|[^ ]+\.keys\.glb:)' "$out/keys.log" || true
if "$py" scripts/check_blender_keys.py --extension "$zip" --bound 0.0001 "${keys[@]}" > /dev/null 2>&1; then
  echo "check_blender: check_blender_keys.py passed a bound of 0.1 mm the keys were not chosen for" >&2
  status=1
fi
printf 'check_blender: %s in %d s (build, extension zip installed, %d takes as GLB and USD imported through its operator and checked, and a library of 4 takes)\n' \
  "$([ "$status" = 0 ] && echo OK || echo FAILED)" "$((SECONDS - start))" "$((${#pairs[@]} / 4))"
exit "$status"
