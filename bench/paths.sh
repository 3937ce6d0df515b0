#!/usr/bin/env bash
# Path benchmark: builds bench_paths in Release (build-bench/) and times
# geodesic paths from one source to 1, 10 and 100 targets on the 44k-vertex
# elephant and the 414k-vertex fandisk, with the tracer's topology cached
# and not, writing
#   bench/out/paths.jsonl   one line per (mesh, target count)
# and the measured block of docs/paths.md. Run it on a quiet machine.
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
REPS="${REPS:-5}"
THREADS="${THREADS:-1}"
command="REPS=$REPS THREADS=$THREADS bench/paths.sh"
mkdir -p "$out/meshes"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target bench_paths bench_subdivide
/usr/bin/python3 "$here/machine.py" "$build" >"$out/paths-machine.md"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
# elephant-s2: 44k vertices; fandisk-s3: 414k (bench/run.sh makes the same).
[[ -s "$out/meshes/elephant-s2.ply" ]] ||
  "$build/bench/bench_subdivide" "$out/meshes/elephant.off" "$out/meshes" --levels 2 --format ply
[[ -s "$out/meshes/fandisk-s3.ply" ]] ||
  "$build/bench/bench_subdivide" "$out/meshes/fandisk.off" "$out/meshes" --levels 3 --format ply
"$build/bench/bench_paths" "$out/meshes/elephant-s2.ply" "$out/meshes/fandisk-s3.ply" \
  --reps "$REPS" --threads "$THREADS" | tee "$out/paths.jsonl"
/usr/bin/python3 "$here/paths_doc.py" "$out/paths.jsonl" --machine "$out/paths-machine.md" \
  --command "$command" --doc "$repo/docs/paths.md"
