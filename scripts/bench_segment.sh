#!/usr/bin/env bash
# Segmentation speed against ruptures, run side by side on the same signals, same machine:
#  (a) exact K-link l2 vs ruptures Dynp(model="l2", jump=1): 3 channels, 10 change points (K = 11).
#      Quick mode: N = 500 (ruptures takes seconds). --full: N = 2000 as well (ruptures ~140 s, run ONCE).
#  (b) penalised l2 (PELT) vs ruptures Pelt(model="l2", jump=1): N = 2000; --full adds N = 100,000
#      (ruptures had not finished that one after 20 minutes on a loaded 2-core machine).
#  (c) our PELT time growth, N = 10^3 .. 10^6.
#  (d) newton model, every body of a synthetic take of real-take size (2752 frames x 25 bodies x 2
#      markers, like a 31-joint BVH; 3990 frames x 15 bodies x 3 markers, like a 44-marker C3D).
# Each ratio line checks that both found the same breakpoints. Exits non-zero if they differ.
set -euo pipefail
cd "$(dirname "$0")/.."
full=0 only=""
for a in "$@"; do
  case "$a" in
    --full) full=1 ;;
    --only=*) only=${a#--only=} ;;  # e.g. --only=pelt:100000 runs that one ruptures comparison alone
    *) echo "usage: $0 [--full] [--only=dynp|pelt:N]" >&2; exit 2 ;;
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

status=0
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
exit $status
