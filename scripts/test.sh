#!/usr/bin/env bash
# Runs every test and check: the one command the README gives, and what .ci/run calls.
#   1. installs the pinned check tools (scripts/setup.sh: .venv, node_modules)
#   2. cargo fmt --check, cargo clippy -D warnings, cargo doc with rustdoc -D warnings (every doc link resolves)
#   3. cargo test (unit, whole-file, malformed corpora, round trips, oracle comparisons)
#   4. the corpus checks: every real file converted and validated (scripts/check_corpus.sh)
#   5. the report page in headless Chromium and the SVG timeline in librsvg (scripts/check_report.sh)
#   6. the Python package: wheel built by maturin, installed into .venv, pytest (scripts/check_python.sh)
#   7. real Blender (bpy 5.0.1): the extension zip built, installed and enabled, annotated exports imported
#      through its operator (scripts/check_blender.sh)
#   8. our FBX and glTF readers against Blender's importers and glTF exporter (scripts/check_readers_blender.sh)
# Exits non-zero at the first failing stage; the last line counts the stages.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TERM_COLOR=never
# A cold CI run gains nothing from incremental caches (several GB of target/ on a shared disk).
[ -n "${CI:-}" ] && export CARGO_INCREMENTAL=0
mkdir -p .cache
passed=0
stage() { echo; echo "=== $1"; }
ok() { passed=$((passed + 1)); }
trap 'echo; echo "checks: $passed passed, 1 failed"' ERR

stage "setup"
bash scripts/setup.sh --blender; ok

stage "cargo fmt --check"
cargo fmt --all -- --check; ok

stage "cargo clippy --all-targets -- -D warnings"
cargo clippy --all-targets --quiet -- -D warnings; ok

stage "cargo doc --no-deps --lib (rustdoc -D warnings)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --lib --quiet; ok

stage "cargo build --release"
cargo build --release --quiet; ok

stage "cargo test"
cargo test --quiet 2>&1 | tee .cache/cargo-test.log
ok

stage "corpus checks"
bash scripts/check_corpus.sh; ok

stage "report page in Chromium, SVG timeline in librsvg"
bash scripts/check_report.sh; ok

stage "Python package (maturin wheel, pytest)"
bash scripts/check_python.sh; ok

stage "real Blender"
bash scripts/check_blender.sh; ok

stage "FBX and glTF readers against real Blender"
bash scripts/check_readers_blender.sh; ok

trap - ERR
echo
echo "checks: $passed passed, 0 failed"
