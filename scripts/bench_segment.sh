#!/usr/bin/env bash
# Segmentation speed against ruptures, run side by side on the same signals, same machine:
#  (a) exact K-link l2 vs ruptures Dynp(model="l2", jump=1): 3 channels, 10 change points (K = 11).
#      Quick mode: N = 500 (ruptures takes seconds). --full: N = 2000 as well (ruptures ~140 s, run ONCE).
#  (b) penalised l2 (PELT) vs ruptures Pelt(model="l2", jump=1): N = 2000; --full adds N = 100,000
#      (ruptures had not finished that one after 20 minutes on a loaded 2-core machine).
#  (c) our PELT time growth, N = 10^3 .. 10^6.
#  (d) newton model, every body of a synthetic take of real-take size (2752 frames x 25 bodies x 2
#      markers, like a 31-joint BVH; 3990 frames x 15 bodies x 3 markers, like a 44-marker C3D).
#  (e) newton model, every body of the two real takes of issue #3 (cmu_01_01_mb.bvh, hdm05 C3D), full
#      DAG (no --max-len), at K = 25 and at the bound --max-error-linf 0.02: wall and CPU seconds of the
#      whole command (read + bodies + rayon over bodies), median of 3; then the direct fit against the fast
#      one on three bodies at --max-len 240 (the direct fit is O(length) per edge), time and total error.
# Each ratio line checks that both found the same breakpoints. Exits non-zero if they differ.
set -euo pipefail
cd "$(dirname "$0")/.."
full=0 only=""
for a in "$@"; do
  case "$a" in
    --full) full=1 ;;
    --only=*) only=${a#--only=} ;;  # --only=pelt:100000: that ruptures comparison alone; --only=takes: (e)
    *) echo "usage: $0 [--full] [--only=dynp:N|pelt:N|takes]" >&2; exit 2 ;;
  esac
done
PY=.venv/bin/python
cargo build --release --quiet --example segment_timing
BIN=target/release/examples/segment_timing
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "machine: $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"

run_pair() { # kind N  -> compares ours and ruptures on one signal
  local kind=$1 n=$2
  "$PY" - "$kind" "$n" "$tmp" "$BIN" <<'PY'
import json, subprocess, sys, time
import numpy as np, ruptures as rpt
kind, n, tmp, binary = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
rng = np.random.default_rng(7)
if kind == "dynp":
    bk = np.sort(rng.choice(np.arange(20, n - 20), 10, replace=False))
else:
    bk = np.arange(n // 20, n, n // 20)[:-1] if n <= 2000 else np.arange(200, n, 200)
x = np.zeros((n, 3))
starts = np.concatenate([[0], bk])
ends = np.concatenate([bk, [n]])
for s, e in zip(starts, ends):
    x[s:e] = rng.normal(0, 4, 3)
x += rng.normal(0, 1, x.shape)
path = f"{tmp}/sig_{kind}_{n}.npy"
np.save(path, x)
ms = 2
pen = float(3 * np.log(n) * 3)
if kind == "dynp":
    ours = json.loads(subprocess.check_output([binary, "dynp", path, "11", str(ms)]))
    t = time.perf_counter(); theirs = rpt.Dynp(model="l2", min_size=ms, jump=1).fit(x).predict(n_bkps=10); tt = time.perf_counter() - t
else:
    ours = json.loads(subprocess.check_output([binary, "pelt", path, repr(pen), str(ms)]))
    t = time.perf_counter(); theirs = rpt.Pelt(model="l2", min_size=ms, jump=1).fit(x).predict(pen=pen); tt = time.perf_counter() - t
same = list(theirs) == ours["bkps"]
print(f"{kind:5s} N={n:>7}: ruptures {tt:9.3f} s, mocapseg {ours['seconds']:.6f} s, ratio {tt / ours['seconds']:10.0f}x, "
      f"same breakpoints: {same} ({len(ours['bkps']) - 1} change points)")
sys.exit(0 if same else 1)
PY
}

takes() {
  cargo build --release --quiet --bin mocapseg
  MS=target/release/mocapseg
  DATA=../shared/data
  median3() { # command... -> "wall user" medians of 3 runs
    for _ in 1 2 3; do /usr/bin/time -f "%e %U" "$@" 2>&1 >/dev/null | tail -1; done |
      sort -n | sed -n 2p
  }
  if [ -f "$DATA/bvh/cmu_01_01_mb.bvh" ]; then
    echo "newton, every body of the real takes, full DAG (no --max-len), $(nproc) cores:"
    for f in "$DATA/bvh/cmu_01_01_mb.bvh" "$DATA/c3d/hdm05_HDM_mm_01-02_03_120.c3d"; do
      for s in "--segments 25" "--max-error-linf 0.02"; do
        read -r wall user < <(median3 "$MS" segment "$f" --model newton $s)
        printf '  %-36s %-22s %6.2f s wall %6.2f s CPU\n' "$(basename "$f")" "$s" "$wall" "$user"
      done
    done
    echo "direct vs fast newton, K = 25, --max-len 240, three bodies of cmu_01_01_mb:"
    for m in newton newton-direct; do
      out=$("$MS" segment "$DATA/bvh/cmu_01_01_mb.bvh" --model $m --segments 25 --max-len 240 \
        --body LeftLeg --body LeftArm --body Spine --json)
      echo "$out" | "$PY" -c 'import json, sys; d = json.load(sys.stdin); print("  %-14s " % sys.argv[1] + ", ".join("%s %.4e m2" % (b["name"], b["total_error"]) for b in d["bodies"]))' $m
      read -r wall user < <(median3 "$MS" segment "$DATA/bvh/cmu_01_01_mb.bvh" --model $m --segments 25 \
        --max-len 240 --body LeftLeg --body LeftArm --body Spine)
      printf '  %-14s %6.2f s wall %6.2f s CPU\n' "$m" "$wall" "$user"
    done
  fi
}

status=0
if [ "$only" = takes ]; then
  takes
  exit 0
fi
if [ -n "$only" ]; then
  run_pair "${only%%:*}" "${only##*:}" || status=1
  exit $status
fi
run_pair dynp 500 || status=1
[ $full = 1 ] && { run_pair dynp 2000 || status=1; }
run_pair pelt 2000 || status=1
[ $full = 1 ] && { run_pair pelt 100000 || status=1; }
echo "growth (ours, PELT l2, 3 channels, a change every 200 samples):"
"$BIN" growth
echo "newton, all bodies, max_len 240 frames (2 s at 120 Hz):"
"$BIN" bodies 2752 25 2 240
"$BIN" bodies 3990 15 3 240
if [ $full = 1 ]; then
  echo "newton, all bodies, no max_len (full DAG):"
  REPEAT=1 "$BIN" bodies 2752 25 2 0
fi

takes
exit $status
