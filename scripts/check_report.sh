#!/usr/bin/env bash
# The report page and timeline in real renderers:
#   - the committed three.js bundle (assets/report/three.min.js) is byte for byte what the pinned npm
#     packages make of assets/report/three-entry.mjs (npm run build:report-three);
#   - `mocapseg report` on a BVH and a C3D sample (and `batch --report` on samples/), then Debian's
#     Chromium (headless, software WebGL) opens each page (scripts/check_report.mjs): no console error,
#     no network request, WebGL canvas not blank, box counts, seek, click, the subject framed and
#     followed, warnings folded, the gaps panel never empty, the error–K curve never above the chosen
#     K's error where it claims to be exact, and with --key-error the key ticks of every body on the
#     error plot; screenshots in out/report-test;
#   - each --svg timeline rendered by rsvg-convert (librsvg) and the PNG checked (scripts/check_svg.mjs).
set -euo pipefail
cd "$(dirname "$0")/.."
bin=target/release/mocapseg
out=out/report-test
cargo build --release --quiet --bins
rm -rf "$out"; mkdir -p "$out"

fresh=$(mktemp -d)
trap 'rm -rf "$fresh"' EXIT
node_modules/.bin/esbuild assets/report/three-entry.mjs --bundle --format=iife --global-name=THREE --minify \
  --legal-comments=eof --target=es2020 --log-level=warning --outfile="$fresh/three.min.js"
if ! cmp -s "$fresh/three.min.js" assets/report/three.min.js; then
  echo "check_report: assets/report/three.min.js differs from what the pinned three and esbuild make; run npm run build:report-three"
  exit 1
fi
grep -q "build:report-three\": \"esbuild assets/report/three-entry.mjs --bundle --format=iife --global-name=THREE --minify --legal-comments=eof --target=es2020" package.json \
  || { echo "check_report: package.json's build:report-three and this check build the bundle differently"; exit 1; }
echo "three.js bundle: assets/report/three.min.js ($(wc -c < assets/report/three.min.js) bytes) is what three $(node -p 'JSON.parse(require("fs").readFileSync("node_modules/three/package.json")).version') and esbuild $(node_modules/.bin/esbuild --version) make"

pages=()
for src in samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh samples/c3dorg-s03_gait-pig.c3d; do
  name=$(basename "${src%.*}")
  "$bin" report "$src" -o "$out/$name.html" --svg "$out/$name.svg" 2> "$out/$name.log" || { cat "$out/$name.log"; exit 1; }
  rsvg-convert "$out/$name.svg" -o "$out/$name.svg.png"
  pages+=("$out/$name.html")
  svgs+=("$out/$name.html" "$out/$name.svg" "$out/$name.svg.png")
done
# sparse keys drawn on the error plot (report --key-error): the gait's markers
"$bin" report samples/c3dorg-s03_gait-pig.c3d -o "$out/gait-keys.html" --key-error 0.002 2> "$out/gait-keys.log" \
  || { cat "$out/gait-keys.log"; exit 1; }
pages+=("$out/gait-keys.html")
# the activity row, with activities put into a page's annotation (no analysis fills them yet)
node scripts/report_with_activities.mjs "$out/pymo_AV_8Walk_Meredith_HVHA_Rep1.html" "$out/with-activities.html"
pages+=("$out/with-activities.html")
# long real takes too, where ../shared is there: cmu_01_01 (2752 frames, 28 bodies, a subject that
# walks across the room) and cmu_14_14 (4653 frames, 24 bodies, whose error–K curves are upper bounds)
for name in cmu_01_01_mb cmu_14_14_exercise; do
  [ -f "../shared/data/bvh/$name.bvh" ] || continue
  "$bin" report "../shared/data/bvh/$name.bvh" -o "$out/$name.html" 2> "$out/$name.log" \
    || { cat "$out/$name.log"; exit 1; }
  pages+=("$out/$name.html")
done
batch_in=(samples/xia_angry_13_000.bvh samples/pymo_AV_8Walk_Meredith_HVHA_Rep1.bvh samples/c3dorg-s03_gait-pig.c3d)
"$bin" batch "${batch_in[@]}" -o "$out/batch" --to glb --report 2> "$out/batch.log" || { cat "$out/batch.log"; exit 1; }
n=$(find "$out/batch" -name '*.html' ! -name index.html | wc -l)
links=$(grep -o '<a href="[^"]*\.html"' "$out/batch/index.html" | wc -l)
if [ "$n" != "${#batch_in[@]}" ] || [ "$links" != "${#batch_in[@]}" ]; then
  echo "check_report: batch --report wrote $n pages and $links index links for ${#batch_in[@]} inputs"; exit 1
fi
echo "batch --report: $n pages and an index linking each ($out/batch/index.html)"
pages+=("$(find "$out/batch" -name 'xia*.html' | head -1)")

node scripts/check_svg.mjs "${svgs[@]}"
node scripts/check_report.mjs "$out" "${pages[@]}"

# The library's page: a library of the samples with report pages, its index in Chromium, a clip followed
# into its take's report at the clip's frame (scripts/check_library_page.mjs).
"$bin" library build samples -o "$out/library" --report --to glb 2> "$out/library.log" || { cat "$out/library.log"; exit 1; }
node scripts/check_library_page.mjs "$out" "$out/library"
