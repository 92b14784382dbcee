#!/usr/bin/env bash
# A fuzz smoke run (by hand; not in scripts/test.sh, see fuzz/README.md): every target of fuzz/ for SECONDS (default 30) on the seed corpus,
# with the campaigns' bounds (fuzz/README.md) and a fixed seed, so that a run is repeatable (a slower
# machine runs a prefix of the same sequence). Not a campaign: it catches, in a few minutes, a reader
# change that breaks on the seeds or near them. Fails at the first target that crashes, times out or runs
# out of memory; the log and the failing input are kept in fuzz/logs/.
set -euo pipefail
cd "$(dirname "$0")/.."
# ufbx's C code with coverage that libFuzzer sees (scripts/fuzz_cc.sh, fuzz/coverage.c)
export CC="$PWD/scripts/fuzz_cc.sh"
seconds=${1:-30}
(cd fuzz && cargo fmt --check)
# a fresh corpus of the seeds alone, so that a run does not depend on what earlier runs added
corpus=$(mktemp -d)
trap 'rm -rf "$corpus"' EXIT
bash scripts/fuzz_corpus.sh "$corpus" > /dev/null
cargo fuzz build --sanitizer none
mkdir -p fuzz/logs
for t in c3d bvh trc acclaim bodies_json convert gltf fbx; do
  log=fuzz/logs/smoke-$t.log
  if ! fuzz/target/x86_64-unknown-linux-gnu/release/"$t" "$corpus/$t" -artifact_prefix="fuzz/logs/smoke-$t-" -seed=1 -max_len=4096 -timeout=1 \
    -rss_limit_mb=1024 -malloc_limit_mb=64 -max_total_time="$seconds" -print_final_stats=1 > "$log" 2>&1; then
    grep -a -E 'panicked|ERROR|SUMMARY|Test unit written' "$log" | head -5 >&2
    echo "fuzz smoke: $t failed (log: $log)" >&2
    exit 1
  fi
  echo "fuzz smoke: $t $(grep -a 'stat::number_of_executed_units' "$log" | awk '{print $2}') executions, no finding"
done
