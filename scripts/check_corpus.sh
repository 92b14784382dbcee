#!/usr/bin/env bash
# The corpus checks: every real capture in ../shared/data (BVH, C3D, glTF, FBX; and samples/) converted with the release binary
# to .glb, .gltf and .usda by `mocapseg batch`, then every output checked by the tools the ecosystem trusts:
#   - Khronos glTF-Validator: 0 errors, 0 warnings on every .glb/.gltf
#   - pygltflib and trimesh load every glTF
#   - usd-core: all UsdValidation validators, 0 errors, 0 warnings; SkelAnimation arrays sized right
#   - round trip (scripts/check_roundtrip.py): world joint / marker positions of every .glb/.gltf (pygltflib,
#     FK over the nodes) and .usda (UsdSkel) against our own FK of the source, 1e-5 m, gaps identical
#   - our C3D and BVH readers against ezc3d, py-c3d and bvhio on the same files (compare_c3d.py also reads
#     our C3D writer's output back with both)
# Prints a summary line per check; exits 1 at the first failing one.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/mocapseg
py=.venv/bin/python
data=../shared/data
out=out/corpus
cargo build --release --quiet --bins --examples  # a no-op when fresh; the examples give the oracles our side
rm -rf "$out"; mkdir -p "$out"

inputs=(samples)
if [ -d "$data" ]; then inputs+=("$data/bvh" "$data/c3d" "$data/gltf" "$data/fbx"); else echo "check_corpus: $data absent: checking samples/ only"; fi

tried=$(find "${inputs[@]}" -type f \( -name '*.bvh' -o -name '*.c3d' -o -name '*.glb' -o -name '*.gltf' -o -name '*.fbx' \) | wc -l)
for ext in glb gltf usda; do
  "$bin" batch "${inputs[@]}" -o "$out/$ext" --to "$ext" --json > "$out/$ext.json" 2> "$out/$ext.log" || {
    cat "$out/$ext.log"; echo "check_corpus: batch to .$ext failed"; exit 1; }
  n=$(find "$out/$ext" -name "*.$ext" | wc -l)
  echo "convert .$ext: $n of $tried files converted, $(grep -c 'warning' "$out/$ext.log" || true) reader warnings"
done

node scripts/validate_gltf.mjs "$out/glb" "$out/gltf"
$py scripts/check_gltf.py $(find "$out/glb" "$out/gltf" -name '*.glb' -o -name '*.gltf' | sort)
# check_usd.py's validation and its UsdSkel round trip run inside check_roundtrip.py (one process, one
# validator registry for every file).
$py scripts/check_roundtrip.py "$out"

# The readers against independent ones; per-file lines in $out/*.log, the summary line here.
oracle() {
  local name=$1; shift
  if "$@" > "$out/$name.log" 2>&1; then tail -n 1 "$out/$name.log"; else cat "$out/$name.log"; echo "check_corpus: $name failed"; exit 1; fi
}
bvh_files=$(find "${inputs[@]}" -type f -name '*.bvh' | sort)
c3d_files=$(find "${inputs[@]}" -type f -name '*.c3d' | sort)
# shellcheck disable=SC2086  # file names in the corpus have no spaces
oracle compare_bvh $py scripts/compare_bvh.py $bvh_files
# shellcheck disable=SC2086
oracle compare_c3d $py scripts/compare_c3d.py $c3d_files

# No blind body: every file segments with the defaults, and every joint or marker that moves (measured by
# an independent reader) is in a body with a real error (scripts/check_bodies.py).
# shellcheck disable=SC2046
oracle check_bodies $py scripts/check_bodies.py --bin "$bin" $(find "${inputs[@]}" -type f \( -name '*.bvh' -o -name '*.c3d' \) | sort)

# Annotated exports: the same files with segments, primitives and episodes, with the defaults a user gets
# (`--episodes` and nothing else); validators again; the document read back from glTF and USD equal to
# `segment --json`, the buffers equal to the plain conversion's.
analysis=(--episodes)
mkdir -p "$out/annotated"
for ext in glb gltf usda; do
  "$bin" batch "${inputs[@]}" -o "$out/annotated/$ext" --to "$ext" --json "${analysis[@]}" \
    > "$out/annotated/$ext.json.tmp" 2> "$out/annotated-$ext.log" || {
    cat "$out/annotated-$ext.log"; echo "check_corpus: annotated batch to .$ext failed"; exit 1; }
  mv "$out/annotated/$ext.json.tmp" "$out/annotated/$ext.json"
  echo "convert --episodes .$ext: $(find "$out/annotated/$ext" -name "*.$ext" | wc -l) of $tried files converted"
done
node scripts/validate_gltf.mjs "$out/annotated/glb" "$out/annotated/gltf" | tail -1
$py scripts/check_gltf.py $(find "$out/annotated/glb" "$out/annotated/gltf" -name '*.glb' -o -name '*.gltf' | sort) | tail -1
$py scripts/check_usd.py $(find "$out/annotated/usda" -name '*.usda' | sort) | tail -1
$py scripts/check_annotation.py "$bin" "$out/annotated" "$out/glb" -- "${analysis[@]}"
