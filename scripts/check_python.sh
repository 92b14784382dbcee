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
t_test=$((SECONDS - t1))
# abi3: the same wheel, unpacked for every other CPython >= 3.9 found (Debian's, pyenv's), segments a sample
# as the CLI does (no numpy needed for that: it is imported only when a Take's arrays are asked for).
others=()
want=$(mktemp)
trap 'rm -f "$want"' EXIT
target/release/mocapseg segment samples/xia_angry_13_000.bvh --segments 3 --json 2> /dev/null > "$want"
candidates=(/usr/bin/python3.*[0-9])
command -v pyenv > /dev/null && candidates+=("$(pyenv root)"/versions/3.*/bin/python3)
mine=$("$py" -c 'import sys; print(sys.version_info[:2])')
seen=" "
for other in "${candidates[@]}"; do
  v=$("$other" -c 'import sys; print(sys.version_info[:2])' 2> /dev/null) || continue
  "$other" -c 'import sys; sys.exit(sys.version_info < (3, 9))' 2> /dev/null || continue
  [ "$v" = "$mine" ] || [[ "$seen" == *" $v "* ]] && continue
  seen="$seen$v "
  site=$(mktemp -d)
  "$py" -m pip install --quiet --no-index --no-deps --target "$site" "$wheel"
  (cd "$site" && "$other" -W ignore -c 'import json, sys, mocapseg
want = json.load(open(sys.argv[1]))
assert mocapseg.segment(sys.argv[2], segments=3) == want, "segment() differs from the CLI"' \
    "$want" "$OLDPWD/samples/xia_angry_13_000.bvh")
  rm -rf "$site"
  others+=("$("$other" -c 'import platform; print(platform.python_version())')")
done
printf 'check_python: OK: wheel %s (%d KiB) built in %d s; pytest %d s\n' "$(basename "$wheel")" \
  "$(($(stat -c %s "$wheel") / 1024))" "$t_build" "$t_test"
echo "check_python: the same wheel run by CPython ${others[*]:-(no other CPython >= 3.9 found)}"
