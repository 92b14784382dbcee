#!/usr/bin/env bash
# Installs, pinned and project-local, every tool the checks need that cargo does not bring:
#   .venv/           Python 3.11 with usd-core, pygltflib, trimesh, ezc3d, c3d (py-c3d), ruptures, numpy, maturin
#                    and pytest (the Python package), dask (its shard example: scripts/requirements-dask.txt)
#   .venv-blender/   Python 3.11 with bpy (real Blender as a module; ~1 GB, only with --blender)
#   node_modules/    the Khronos glTF-Validator (npm gltf-validator); three, esbuild, playwright-core (report)
#   Debian packages  chromium and librsvg2-bin (rsvg-convert) for the report test, when missing (apt-get)
# Idempotent: a tree already set up for the same pinned lists is not reinstalled. Wheels are kept in a
# wheelhouse outside the tree (MOCAPSEG_WHEELS, default ~/.cache/mocapseg/wheels) so that a fresh clone on the
# same machine (as CI is) installs without downloading again; npm keeps its cache in ~/.npm as usual.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
wheels=${MOCAPSEG_WHEELS:-$HOME/.cache/mocapseg/wheels}
mkdir -p "$wheels"
PY=${PYTHON:-python3}

want_blender=0
for a in "$@"; do [ "$a" = "--blender" ] && want_blender=1; done

stamp() { cat "$@" | sha256sum | cut -c1-16; }
# install VENV REQUIREMENTS: fills the wheelhouse (a no-op when every pinned wheel is there), then installs
# from it alone. No pip cache: the wheelhouse is the cache, and a second copy of bpy's 300-MB wheel in
# ~/.cache/pip is what a nearly full disk cannot spare.
install() {
  "$1/bin/pip" download --quiet --no-cache-dir --find-links "$wheels" -d "$wheels" -r "$2"
  "$1/bin/pip" install --quiet --no-cache-dir --no-index --find-links "$wheels" -r "$2"
}

# The disk is shared with other machines' work and has been seen with 300 MB free. Say so in one line
# before the first install fails halfway with ENOSPC: what is free, where, and what a run of the checks
# from this state needs (MiB: .venv 700, .venv-blender 1100, cargo's target/ 4500 cold (3.8 GB measured on
# a clean clone), 1500 warm).
need=1500
[ -d target ] || need=4500
[ -f .venv/.stamp ] || need=$((need + 700))
[ "$want_blender" = 1 ] && [ ! -f .venv-blender/.stamp ] && need=$((need + 1100))
free=$(df -Pm . | awk 'NR == 2 { print $4 }')
if [ -n "$free" ] && [ "$free" -lt "$need" ]; then
  echo "setup: $(pwd): only $free MiB free on its disk; the checks need about $need MiB from here" \
    "(.venv, .venv-blender with bpy, cargo's target/). Free some space and run again." >&2
  exit 1
fi

venv_lists=(scripts/requirements.txt scripts/requirements-dask.txt)
if [ ! -f .venv/.stamp ] || [ "$(cat .venv/.stamp)" != "$(stamp "${venv_lists[@]}")" ]; then
  echo "setup: creating .venv from ${venv_lists[*]}" >&2
  rm -rf .venv
  "$PY" -m venv .venv
  for list in "${venv_lists[@]}"; do install .venv "$list"; done
  stamp "${venv_lists[@]}" > .venv/.stamp
fi

if [ ! -f node_modules/.stamp ] || [ "$(cat node_modules/.stamp)" != "$(stamp package-lock.json)" ]; then
  echo "setup: installing node_modules from package-lock.json" >&2
  npm ci --silent --no-audit --no-fund
  stamp package-lock.json > node_modules/.stamp
fi

# The report test (scripts/check_report.sh) drives Debian's Chromium and renders SVG with librsvg; CI runs
# as root on a bare machine, where apt-get installs them.
missing=()
[ -x /usr/bin/chromium ] || missing+=(chromium)
command -v rsvg-convert > /dev/null || missing+=(librsvg2-bin)
# the ufbx crate (FBX input) compiles its C library with cc
command -v cc > /dev/null || missing+=(gcc)
if [ "${#missing[@]}" -gt 0 ]; then
  echo "setup: apt-get install ${missing[*]}" >&2
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}" fonts-dejavu-core > /dev/null
fi

if [ "$want_blender" = 1 ]; then
  if [ ! -f .venv-blender/.stamp ] || [ "$(cat .venv-blender/.stamp)" != "$(stamp scripts/requirements-blender.txt)" ]; then
    echo "setup: creating .venv-blender (bpy, about 1 GB)" >&2
    rm -rf .venv-blender
    "$PY" -m venv .venv-blender
    install .venv-blender scripts/requirements-blender.txt
    stamp scripts/requirements-blender.txt > .venv-blender/.stamp
  fi
fi
