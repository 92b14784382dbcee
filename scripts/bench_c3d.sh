#!/usr/bin/env bash
# Benchmark our C3D reader against ezc3d and py-c3d on a >= 100 MB file.
#
# Builds the file from a real one (hdm05, float storage, 44 markers) by repeating its frames with our writer
# (examples/c3d_convert --repeat), so it also has > 65535 frames (TRIAL/LONG_FRAMES path). Then times,
# 3 runs each, median: our release reader (examples/c3d_read, streaming), ezc3d.c3d(path), py-c3d's
# Reader.read_frames over every frame. Peak memory is /usr/bin/time -v's maximum RSS (for Python it
# includes the interpreter). Prints the ratios; exits 1 if a reader disagrees on the frame count.
#
# Usage: scripts/bench_c3d.sh [REPEAT]   (default 37: 147,630 frames, ~104 MB)
set -euo pipefail
cd "$(dirname "$0")/.."
REPEAT="${1:-37}"
PY=.venv/bin/python
SRC=../shared/data/c3d/hdm05_HDM_mm_01-02_03_120.c3d
OUT=target/bench
BIG="$OUT/big.c3d"
mkdir -p "$OUT"
[ -x /usr/bin/time ] || { echo "needs /usr/bin/time (apt-get install time)"; exit 2; }
cargo build --release --quiet --example c3d_convert --example c3d_read
if [ ! -f "$BIG" ] || [ "$SRC" -nt "$BIG" ]; then
  ./target/release/examples/c3d_convert "$SRC" "$BIG" --repeat "$REPEAT"
fi
SIZE=$(stat -c %s "$BIG")
echo "file: $BIG, $SIZE bytes"

# Runs "$@" under /usr/bin/time -v; prints "<seconds> <maxrss_kB> <stdout>". The program prints its own
# time as the first token of its last line when it has one (Python: the read alone, without the import).
run() {
  local log; log=$(mktemp)
  local out; out=$(/usr/bin/time -v "$@" 2>"$log")
  local rss; rss=$(grep "Maximum resident set size" "$log" | awk '{print $NF}')
  local wall; wall=$(grep "Elapsed (wall clock)" "$log" | awk '{print $NF}' | awk -F: '{ if (NF==3) print $1*3600+$2*60+$3; else print $1*60+$2 }')
  rm -f "$log"
  echo "$wall $rss $out"
}

median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }

declare -a ours_t ours_m ez_t ez_m py_t py_m
for i in 1 2 3; do
  read -r t m rest < <(run ./target/release/examples/c3d_read "$BIG"); ours_t+=("$t"); ours_m+=("$m"); ours_out="$rest"
  read -r _ m t rest < <(run $PY -c "
import sys, time, ezc3d
t = time.perf_counter(); c = ezc3d.c3d(sys.argv[1]); dt = time.perf_counter() - t
print(dt, 'frames=%d' % c['data']['points'].shape[2])" "$BIG"); ez_t+=("$t"); ez_m+=("$m"); ez_out="$rest"
  read -r _ m t rest < <(run $PY -c "
import sys, time, warnings, c3d
warnings.simplefilter('ignore')
t = time.perf_counter(); n = 0
with open(sys.argv[1], 'rb') as h:
    for _ in c3d.Reader(h).read_frames(copy=False): n += 1
print(time.perf_counter() - t, 'frames=%d' % n)" "$BIG"); py_t+=("$t"); py_m+=("$m"); py_out="$rest"
done
echo "ours:   $ours_out; times ${ours_t[*]} s; max RSS ${ours_m[*]} kB"
echo "ezc3d:  $ez_out; times ${ez_t[*]} s; max RSS ${ez_m[*]} kB"
echo "py-c3d: $py_out; times ${py_t[*]} s; max RSS ${py_m[*]} kB"
frames_ours=$(echo "$ours_out" | sed -E 's/.*frames=([0-9]+).*/\1/')
for o in "$ez_out" "$py_out"; do
  f=$(echo "$o" | sed -E 's/.*frames=([0-9]+).*/\1/')
  [ "$f" = "$frames_ours" ] || { echo "FAIL: frame count $f vs ours $frames_ours"; exit 1; }
done
# An int-storage file of the same size (Xsens, 40 markers, > 65535 frames, 320-byte frames): frame counts
# must agree (a padding block must not read as a frame) and our peak memory is reported; one run, untimed.
# The Take keeps integer samples compact (take::IntSamples), so the peak is about the file's size.
BIGI="$OUT/big_int.c3d"
SRCI=../shared/data/c3d/c3dorg-s34_xsens_AlbertoINT.c3d
[ -f "$BIGI" ] && [ "$BIGI" -nt ./target/release/examples/c3d_convert ] || \
  ./target/release/examples/c3d_convert "$SRCI" "$BIGI" --repeat 66
SIZEI=$(stat -c %s "$BIGI")
read -r _ mi oi < <(run ./target/release/examples/c3d_read "$BIGI")
fi_ours=$(echo "$oi" | sed -E 's/.*frames=([0-9]+).*/\1/')
fi_oracles=$($PY -c "
import sys, warnings, ezc3d, c3d
warnings.simplefilter('ignore')
print(ezc3d.c3d(sys.argv[1])['data']['points'].shape[2], c3d.Reader(open(sys.argv[1], 'rb')).frame_count)" "$BIGI")
echo "int file: $BIGI, $SIZEI bytes; ours $oi, max RSS $mi kB; ezc3d and py-c3d frames: $fi_oracles"
for f in $fi_oracles; do [ "$f" = "$fi_ours" ] || { echo "FAIL: int file frame count $f vs ours $fi_ours"; exit 1; }; done
awk -v m="$mi" -v s="$SIZEI" 'BEGIN { printf "int file: our peak memory / file size %.2f (the Take holds the file'"'"'s 8 bytes per sample, decoded as read)\n", m*1024/s }'

T=$(median "${ours_t[@]}"); E=$(median "${ez_t[@]}"); P=$(median "${py_t[@]}")
M=$(median "${ours_m[@]}"); EM=$(median "${ez_m[@]}"); PM=$(median "${py_m[@]}")
awk -v t="$T" -v e="$E" -v p="$P" -v m="$M" -v em="$EM" -v pm="$PM" -v s="$SIZE" 'BEGIN {
  printf "summary: %.1f MB, %d frames; ours %.3f s, ezc3d %.3f s (%.1fx slower than ours), py-c3d %.3f s (%.1fx); ", s/1e6, '"$frames_ours"', t, e, e/t, p, p/t;
  printf "peak memory / file size: ours %.2f, ezc3d %.2f, py-c3d %.2f\n", m*1024/s, em*1024/s, pm*1024/s }'
