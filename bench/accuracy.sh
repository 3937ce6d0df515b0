#!/usr/bin/env bash
# Accuracy benchmark (issue 5): builds bench_accuracy in Release (build-bench/)
# and writes bench/out/accuracy.jsonl and bench/out/accuracy.md (the README's
# table): every heatgeo variant and CGAL's two heat-method modes against exact
# geodesics (CGAL Surface_mesh_shortest_path) or analytic distances, on the
# libcgal-demo meshes, procedural ones and sliver-heavy versions of each.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="$repo/build-bench"
out="$here/out"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target bench_accuracy
mkdir -p "$out/meshes"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
m="$out/meshes"
"$build/bench/bench_accuracy" "$m/elephant.off" "$m/cow.off" "$m/fandisk.off" "$m/blobby_3cc.off" \
  "$m/elephant-with-holes.off" "$m/sphere966.off" "$m/cube_quad.off" \
  --gen sphere:5 --gen torus:96:48 --gen strip:4 ${EXTRA:-} >"$out/accuracy.jsonl"
/usr/bin/python3 "$here/accuracy_table.py" "$out/accuracy.jsonl" >"$out/accuracy.md"
cat "$out/accuracy.md"

# Large meshes (LARGE=1; about 10 minutes and 8 GB here): a ~2.6M-vertex
# icosphere against great circles, and fandisk subdivided to 1.66M vertices
# against CGAL's exact distances on the original surface, near and far from
# the source. heatgeo only: CGAL's heat method does not finish at these sizes
# in reasonable time (see bench/run.sh).
if [[ "${LARGE:-0}" == 1 ]]; then
  "$build/bench/bench_accuracy" --heatgeo-only --no-slivers --subdivided "$m/fandisk.off:4" \
    --gen sphere:9 >"$out/accuracy-large.jsonl"
  /usr/bin/python3 "$here/accuracy_table.py" --regions "$out/accuracy-large.jsonl" \
    >"$out/accuracy-large.md"
  cat "$out/accuracy-large.md"
fi
