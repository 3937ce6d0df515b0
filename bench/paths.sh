#!/usr/bin/env bash
# Path benchmark: builds bench_paths in Release (build-bench/) and times
# geodesic paths from one source to 1, 10 and 100 targets on the 44k-vertex
# elephant and the 414k-vertex fandisk (bench/run.sh makes both), writing
#   bench/out/paths.jsonl   one line per (mesh, target count)
#
# Environment:
#   REPS=5      repetitions per target count (median reported)
#   THREADS=1   threads of the query and of the traces
#   JOBS=2      build parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="$repo/build-bench"
out="$here/out"
mkdir -p "$out"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target bench_paths
meshes=()
for m in elephant-s2.ply fandisk-s3.ply; do
  [[ -s "$out/meshes/$m" ]] && meshes+=("$out/meshes/$m")
done
if [[ ${#meshes[@]} -eq 0 ]]; then
  echo "no meshes in $out/meshes: run bench/run.sh first (it subdivides them)" >&2
  exit 1
fi
"$build/bench/bench_paths" "${meshes[@]}" --reps "${REPS:-5}" --threads "${THREADS:-1}" \
  | tee "$out/paths.jsonl"
