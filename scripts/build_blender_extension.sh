#!/usr/bin/env bash
# Builds the Blender extension zip from scripts/blender/ (blender_manifest.toml, __init__.py,
# mocapseg_import.py) with Blender's own extension builder, which honours the manifest's [build]
# paths_exclude_pattern: `blender --command extension build` when a Blender is on PATH, else the same builder
# (bl_pkg's cli/blender_ext.py) from the bpy module in .venv-blender (scripts/setup.sh --blender).
# Prints the zip's path on stdout: install it with Blender > Preferences > Get Extensions > Install from Disk.
#   usage: scripts/build_blender_extension.sh [OUT_DIR]   (default: target/blender-extension)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-target/blender-extension}
mkdir -p "$out"
id=$(sed -n 's/^id *= *"\(.*\)"/\1/p' scripts/blender/blender_manifest.toml)
version=$(sed -n 's/^version *= *"\(.*\)"/\1/p' scripts/blender/blender_manifest.toml)
zip="$out/$id-$version.zip"
rm -f "$zip"
if command -v blender > /dev/null; then
  blender --factory-startup --command extension build --source-dir scripts/blender --output-dir "$out" > /dev/null
elif [ -x .venv-blender/bin/python ]; then
  py=.venv-blender/bin/python
  cli=$("$py" -c 'import bpy, os; print(os.path.join(bpy.utils.system_resource("SCRIPTS"), "addons_core", "bl_pkg", "cli", "blender_ext.py"))' 2> /dev/null)
  "$py" "$cli" build --source-dir scripts/blender --output-dir "$out" > /dev/null
else
  echo "build_blender_extension: neither blender on PATH nor .venv-blender: run scripts/setup.sh --blender" >&2
  exit 2
fi
if [ ! -f "$zip" ]; then
  echo "build_blender_extension: the builder made no $zip" >&2
  exit 1
fi
echo "$zip"
