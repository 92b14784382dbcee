#!/usr/bin/env bash
# The Python package (python/): clippy on its native module, the abi3 wheel built by maturin (profile
# `wheel`) into target/wheels, installed into .venv (pip, from the wheel alone), and python/tests run with
# pytest against it (they call target/release/mocapseg, which `cargo build --release` makes first).
# Prints pytest's summary and a last line with the wheel's build time, its size and the tests' time.
#   usage: scripts/check_python.sh
set -euo pipefail
cd "$(dirname "$0")/.."
py=.venv/bin/python
if [ ! -x .venv/bin/maturin ]; then
  echo "check_python: .venv/bin/maturin is missing: run scripts/setup.sh" >&2
  exit 2
fi
cargo clippy -p mocapseg-python --all-targets --quiet -- -D warnings
[ -x target/release/mocapseg ] || cargo build --release --quiet
t0=$SECONDS
rm -f target/wheels/mocapseg-*.whl
.venv/bin/maturin build -m python/Cargo.toml --out target/wheels --interpreter "$py"
wheel=$(ls target/wheels/mocapseg-*-abi3-*.whl)
t_build=$((SECONDS - t0))
.venv/bin/pip install --quiet --no-index --no-deps --force-reinstall "$wheel"
t1=$SECONDS
"$py" -m pytest -q -p no:cacheprovider -W ignore::mocapseg._errors.MocapsegWarning python/tests
printf 'check_python: OK: wheel %s (%d KiB) built in %d s; pytest %d s\n' "$(basename "$wheel")" \
  "$(($(stat -c %s "$wheel") / 1024))" "$t_build" "$((SECONDS - t1))"
