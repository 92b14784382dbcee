#!/usr/bin/env bash
# Differential check of a refactor: reads every file of DIR with two builds of mocapseg and fails when
# any output differs. For each file: `inspect` (stdout and stderr), `convert` to each of EXTS (exit code,
# messages with the output path masked, and the output byte for byte), and `convert --ignore-residual` to
# C3D for .c3d inputs. A file's name needs its format's extension, so DIR's files are copied into a scratch
# folder with EXT appended when they lack one (a fuzz corpus's files are named by their hash).
#
# Usage: scripts/compare_builds.sh OLD_BINARY NEW_BINARY DIR [EXT] [EXTS]
#   e.g.  git stash; cargo build --release; cp target/release/mocapseg /tmp/old; git stash pop
#         cargo build --release
#         scripts/compare_builds.sh /tmp/old target/release/mocapseg fuzz/corpus/c3d c3d
#         scripts/compare_builds.sh /tmp/old target/release/mocapseg ../shared/data/c3d c3d "glb usda c3d trc"
# EXT (default: keep the names) is appended to names without a dot; EXTS defaults to "glb".
# Prints one line per difference (at most 20) and a summary; exits 1 on any difference.
set -euo pipefail
old=$(realpath "$1") new=$(realpath "$2") dir=$3 ext=${4:-} exts=${5:-glb}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/in" "$work/a" "$work/b"
for f in "$dir"/*; do
  [ -f "$f" ] || continue
  name=$(basename "$f")
  [[ -n "$ext" && "$name" != *.* ]] && name="$name.$ext"
  cp "$f" "$work/in/$name"
done
files=0 runs=0 differ=0
note() { differ=$((differ + 1)); [ "$differ" -le 20 ] && echo "differs: $*"; return 0; }
# run SIDE BINARY ARGS...: the exit code and the messages (output path masked) into SIDE/log
run() {
  local side=$1 bin=$2; shift 2
  set +e
  "$bin" "$@" > "$work/$side/log" 2>&1
  echo "exit $?" >> "$work/$side/log"
  set -e
  sed -i "s#$work/$side/#OUT/#g" "$work/$side/log"
}
for f in "$work"/in/*; do
  files=$((files + 1))
  name=$(basename "$f")
  run a "$old" inspect "$f"; run b "$new" inspect "$f"; runs=$((runs + 1))
  cmp -s "$work/a/log" "$work/b/log" || note "$name: inspect"
  for e in $exts; do
    rm -f "$work/a/out.$e" "$work/b/out.$e"
    run a "$old" convert "$f" -o "$work/a/out.$e"; run b "$new" convert "$f" -o "$work/b/out.$e"
    runs=$((runs + 1))
    cmp -s "$work/a/log" "$work/b/log" || note "$name: convert to .$e: messages or exit code"
    if [ -f "$work/a/out.$e" ] || [ -f "$work/b/out.$e" ]; then
      cmp -s "$work/a/out.$e" "$work/b/out.$e" || note "$name: convert to .$e: output"
    fi
  done
  if [[ "$name" == *.c3d ]]; then
    rm -f "$work/a/out.c3d" "$work/b/out.c3d"
    run a "$old" convert "$f" --ignore-residual -o "$work/a/out.c3d"
    run b "$new" convert "$f" --ignore-residual -o "$work/b/out.c3d"
    runs=$((runs + 1))
    cmp -s "$work/a/log" "$work/b/log" || note "$name: --ignore-residual: messages or exit code"
    if [ -f "$work/a/out.c3d" ] || [ -f "$work/b/out.c3d" ]; then
      cmp -s "$work/a/out.c3d" "$work/b/out.c3d" || note "$name: --ignore-residual: output"
    fi
  fi
done
echo "compare_builds: $files files, $runs runs of each build, $differ differences"
[ "$differ" -eq 0 ]
