#!/usr/bin/env bash
# Distance tables and closest points (bench_table) on elephant at 44k and
# 710k vertices, beside our single query and CGAL's, written into the
# measured block of docs/nearest.md. Run it on a quiet machine.
#
# Environment: REPS=5 (tables, medians), QUERIES=9, POINTS=20000, JOBS=2.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="$repo/build-bench"
out="$here/out"
REPS="${REPS:-5}"
QUERIES="${QUERIES:-9}"
POINTS="${POINTS:-20000}"
JOBS="${JOBS:-2}"
command="REPS=$REPS QUERIES=$QUERIES POINTS=$POINTS bench/nearest.sh"

mkdir -p "$out/meshes"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"$JOBS" --target bench_table bench_subdivide
/usr/bin/python3 "$here/machine.py" "$build" >"$out/nearest-machine.md"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
if [[ ! -s "$out/meshes/elephant-s4.ply" ]]; then
  "$build/bench/bench_subdivide" "$out/meshes/elephant.off" "$out/meshes" --levels 1,2,3,4 --format ply
fi
: >"$out/nearest.jsonl"
"$build/bench/bench_table" "$out/meshes/elephant-s2.ply" --rows 64,256 --chunks 8,16,32,64 \
  --reps "$REPS" --queries "$QUERIES" --points "$POINTS" >>"$out/nearest.jsonl"
# 710k vertices: 64 rows, fewer chunk sizes (a row costs tens of ms there).
"$build/bench/bench_table" "$out/meshes/elephant-s4.ply" --rows 64 --chunks 16,64 \
  --reps "$REPS" --queries "$QUERIES" --points "$POINTS" >>"$out/nearest.jsonl"
/usr/bin/python3 "$here/nearest_doc.py" "$out/nearest.jsonl" --machine "$out/nearest-machine.md" \
  --command "$command" --doc "$repo/docs/nearest.md"
