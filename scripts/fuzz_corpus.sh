#!/usr/bin/env bash
# Fills fuzz/corpus/TARGET/ (git-ignored; or DIR/TARGET/ with an argument DIR) with the seeds of every fuzz target: the real files of
# ../shared/data (when present) and samples/, the small hand-made seeds and the past findings committed in
# fuzz/seeds/TARGET/ and tests/malformed/, and for `acclaim` and `convert` the framings those targets read
# (see fuzz/fuzz_targets/). Idempotent; an existing corpus keeps what the fuzzer added to it.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${MOCAPSEG_DATA:-../shared/data}
out=${1:-fuzz/corpus}
mkdir -p "$out"/{c3d,bvh,trc,acclaim,bodies_json,convert,gltf,fbx}

# put TARGET FILE [NAME]: copy a file in, named after its content so that reruns do not duplicate it.
put() {
  local name
  name=${3:-$(sha1sum "$2" | cut -c1-16)}
  cp "$2" "$out/$1/$name"
}
shopt -s nullglob
for f in "$data"/c3d/*.c3d samples/*.c3d fuzz/seeds/c3d/* tests/malformed/c3d/*; do put c3d "$f"; done
for f in "$data"/bvh/*.bvh samples/*.bvh fuzz/seeds/bvh/* tests/malformed/bvh/*; do put bvh "$f"; done
for f in "$data"/trc/*.trc fuzz/seeds/trc/* tests/malformed/trc/*; do put trc "$f"; done
for f in presets/*.json fuzz/seeds/bodies_json/* tests/malformed/bodies_json/*; do put bodies_json "$f"; done
for f in "$data"/asfamc/*.asf fuzz/seeds/acclaim/* tests/malformed/acclaim/*; do put acclaim "$f"; done
# gltf: the real GLBs and our own GLB of each BVH sample; fbx: the real FBX files (binary and ASCII)
for f in "$data"/gltf/*.glb "$data"/gltf/*.gltf fuzz/seeds/gltf/* tests/malformed/gltf/*; do put gltf "$f"; done
if [ -x target/release/mocapseg ]; then
  for f in samples/*.bvh; do
    target/release/mocapseg convert "$f" -o "$out/gltf/$(basename "$f" .bvh).glb" > /dev/null 2>&1 || true
  done
fi
for f in "$data"/fbx/*.fbx fuzz/seeds/fbx/* tests/malformed/fbx/*; do put fbx "$f"; done

tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# acclaim: an ASF, a NUL, then an AMC of the same subject (its first 64 KiB: the fuzzer's -max_len cuts
# the rest anyway).
for amc in "$data"/asfamc/*.amc; do
  base=$(basename "$amc" .amc)
  asf="$data/asfamc/${base%_*}.asf"
  [ -f "$asf" ] || asf=$(ls "$data"/asfamc/"${base%%_*}"_*.asf 2> /dev/null | head -1)
  [ -f "$asf" ] || continue
  { cat "$asf"; printf '\0'; head -c 65536 "$amc"; } > "$tmp/pair"
  put acclaim "$tmp/pair"
done
# convert: the mode byte (bits 0-1: the name .c3d .bvh .trc .asf; bit 2: analyse), then the file: every
# seed of the readers once plain and, cut to its first 64 KiB, once analysed.
i=0
for t in c3d bvh trc acclaim; do
  for f in "$out/$t"/*; do
    [ "$t" = acclaim ] && grep -q -a -P '\x00' "$f" && continue
    { printf "\\x0$i"; cat "$f"; } > "$tmp/plain"
    put convert "$tmp/plain"
    { printf "\\x0$((i + 4))"; head -c 65536 "$f"; } > "$tmp/analysed"
    put convert "$tmp/analysed"
  done
  i=$((i + 1))
done
for f in fuzz/seeds/convert/*; do put convert "$f"; done
for t in c3d bvh trc acclaim bodies_json convert gltf fbx; do
  echo "fuzz corpus $t: $(ls "$out/$t" | wc -l) files, $(du -sh "$out/$t" | cut -f1)"
done
