#!/usr/bin/env bash
# Installs cargo-fuzz, pinned, for the fuzz targets in fuzz/ (see fuzz/README.md): the campaigns, run by
# hand, and the smoke run (scripts/fuzz_smoke.sh; not a stage of scripts/test.sh, see fuzz/README.md).
# Idempotent: an installed cargo-fuzz of the pinned version is kept.
set -euo pipefail
version=0.13.2
if cargo fuzz --version 2> /dev/null | grep -q " $version\$"; then
  exit 0
fi
echo "setup_fuzz: cargo install cargo-fuzz --version $version --locked" >&2
cargo install cargo-fuzz --version "$version" --locked
