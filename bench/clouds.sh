#!/usr/bin/env bash
# A point cloud's prepare time and bytes held beside the mesh over the same
# vertices (bench_clouds), from 10k to 1M points, checked against the
# server's default cache budget, written into the generated block of
# docs/point-clouds.md. Clouds are real meshes' vertices (elephant
# subdivided once and four times, fandisk twice) and a generated torus of
# 1M vertices in nearly square cells.
#
# Environment: REPS=3 (prepares below 500k vertices, medians), LARGE_REPS=1
# (from 500k), JOBS=2, BUILD=DIR (an already configured build directory:
# only bench_clouds and bench_subdivide are built there), NOTE=TEXT (a line
# on the run's conditions, such as other work sharing the machine).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
out="$here/out"
REPS="${REPS:-3}"
LARGE_REPS="${LARGE_REPS:-1}"
JOBS="${JOBS:-2}"
command="REPS=$REPS LARGE_REPS=$LARGE_REPS bench/clouds.sh"

if [[ -n "${BUILD:-}" ]]; then
  build="$BUILD"
else
  build="$repo/build-bench"
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
    -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
fi
cmake --build "$build" -j"$JOBS" --target bench_clouds bench_subdivide
mkdir -p "$out/meshes"
/usr/bin/python3 "$here/machine.py" "$build" >"$out/clouds-machine.md"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
m="$out/meshes"
if [[ ! -s "$m/elephant-s4.ply" || ! -s "$m/elephant-s1.ply" ]]; then
  "$build/bench/bench_subdivide" "$m/elephant.off" "$m" --levels 1,2,3,4 --format ply
fi
if [[ ! -s "$m/fandisk-s2.ply" ]]; then
  "$build/bench/bench_subdivide" "$m/fandisk.off" "$m" --levels 2 --format ply
fi
# 1826 x 548 cells of about equal sides on a torus of radii 1 and 0.3
# (1,000,648 vertices): no slivers, so the mesh is not refined.
"$build/bench/bench_clouds" --reps "$REPS" --large-reps "$LARGE_REPS" \
  "$m/elephant-s1.ply" "$m/fandisk-s2.ply" "$m/elephant-s4.ply" --gen torus:1826:548 \
  >"$out/clouds.jsonl"
/usr/bin/python3 "$here/clouds_doc.py" "$out/clouds.jsonl" --machine "$out/clouds-machine.md" \
  --command "$command" --note "${NOTE:-}" --config "$repo/server/include/heatgeo/server/config.h" \
  --doc "$repo/docs/point-clouds.md"
