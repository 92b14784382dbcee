#!/usr/bin/env bash
# The C compiler of the fuzz builds (CC, set by scripts/fuzz_campaign.sh and fuzz_smoke.sh): GCC, and
# for ufbx.c (the FBX reader's C library) GCC with -fsanitize-coverage=trace-pc, its callback renamed to
# mocapseg_fuzz_trace_pc and fuzz/coverage.c linked into the same object, so that libFuzzer sees the
# edges of ufbx's code (see fuzz/coverage.c). Every other compilation passes through unchanged.
set -euo pipefail
out="" src=""
args=("$@")
for ((i = 0; i < ${#args[@]}; i++)); do
  case ${args[i]} in
    -o) out=${args[i + 1]} ;;
    */ufbx.c | ufbx.c) src=${args[i]} ;;
  esac
done
if [[ -z "$src" || -z "$out" ]]; then
  exec gcc "$@"
fi
gcc -fsanitize-coverage=trace-pc "$@"
objcopy --redefine-sym __sanitizer_cov_trace_pc=mocapseg_fuzz_trace_pc "$out"
gcc -O2 -fPIC -c "$(dirname "$0")/../fuzz/coverage.c" -o "$out.coverage.o"
ld -r "$out" "$out.coverage.o" -o "$out.merged.o"
mv "$out.merged.o" "$out"
rm -f "$out.coverage.o"
