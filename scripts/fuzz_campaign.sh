#!/usr/bin/env bash
# One fuzz campaign: scripts/fuzz_campaign.sh TARGET SANITIZER MAX_LEN RUNS SECONDS
#   TARGET     a target of fuzz/fuzz_targets (c3d, bvh, trc, acclaim, bodies_json, convert, gltf, fbx)
#   SANITIZER  none, or address (AddressSanitizer, through RUSTC_BOOTSTRAP=1 on the stable toolchain)
#   MAX_LEN    the longest input, bytes
#   RUNS       stop after this many executions ...  SECONDS  ... or after this long, whichever comes first
# One process, one worker (libFuzzer's default; the machine is shared). Each input may take 1 s
# (-timeout=1); one allocation may take 64 MiB and the process 1 GiB (-malloc_limit_mb, -rss_limit_mb): 64
# times the largest input of 1 MiB, where the largest legitimate expansion measured is a BVH's (a rotation,
# 32 bytes, per 6 bytes of text: about 11 times with a vector's doubling). The log goes to
# fuzz/logs/TARGET-SANITIZER-MAX_LEN.log; its last lines are libFuzzer's final statistics. Needs
# scripts/setup_fuzz.sh and scripts/fuzz_corpus.sh first.
set -euo pipefail
cd "$(dirname "$0")/.."
# ufbx's C code with coverage that libFuzzer sees (scripts/fuzz_cc.sh, fuzz/coverage.c)
export CC="$PWD/scripts/fuzz_cc.sh"
target=$1 sanitizer=$2 max_len=$3 runs=$4 seconds=$5
mkdir -p fuzz/logs
log=fuzz/logs/$target-$sanitizer-$max_len.log
# each sanitizer builds in its own target directory, so that switching does not rebuild the other
env=() dir=fuzz/target
[ "$sanitizer" = address ] && env=(RUSTC_BOOTSTRAP=1) dir=fuzz/target/asan
start=$(date +%s)
set +e
env "${env[@]}" cargo fuzz run --sanitizer "$sanitizer" --target-dir "$dir" "$target" "fuzz/corpus/$target" -- \
  -max_len="$max_len" -timeout=1 -rss_limit_mb=1024 -malloc_limit_mb=64 \
  -runs="$runs" -max_total_time="$seconds" -print_final_stats=1 > "$log" 2>&1
rc=$?
set -e
end=$(date +%s)
cov=$(grep -a -E '^#[0-9]+[[:space:]]+(DONE|INITED|NEW|REDUCE|pulse)' "$log" | tail -1 | grep -o -E 'cov: [0-9]+ ft: [0-9]+')
execs=$(grep -a 'stat::number_of_executed_units' "$log" | awk '{print $2}')
rate=$(grep -a 'stat::average_exec_per_sec' "$log" | awk '{print $2}')
rss=$(grep -a 'stat::peak_rss_mb' "$log" | awk '{print $2}')
slow=$(grep -a 'stat::slowest_unit_time_sec' "$log" | awk '{print $2}')
echo "$target sanitizer=$sanitizer max_len=$max_len exit=$rc execs=${execs:-?} exec/s=${rate:-?} ${cov:-cov: ?} peak_rss_mb=${rss:-?} slowest_s=${slow:-?} wall_s=$((end - start))"
exit "$rc"
