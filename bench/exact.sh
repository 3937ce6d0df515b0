#!/usr/bin/env bash
# Exact geodesics against CGAL's exact method (Surface_mesh_shortest_path):
# bench_exact on three ~5k-vertex meshes (fandisk, bull, mech-holes-shark from
# libcgal-demo), elephant subdivided to 44k and fandisk subdivided to 104k,
# the same source vertex for both in one process. Writes
#   bench/out/exact.jsonl         one line per mesh (bench_exact)
#   bench/out/exact-machine.md    the machine, read at run time (bench/machine.py)
#   bench/out/exact.md            the table (bench/exact_table.py)
# and the exact:begin ... exact:end block of docs/accuracy-results.md.
#
# Environment:
#   RUNS=5    runs per mesh; times are medians
#   LARGE=1   0: skip fandisk at 104k, where CGAL alone takes minutes and
#             about 11 GB (one run there)
#   BUILD=    an already configured build tree to use as it is (default:
#             build-bench/, configured here)
#   JOBS=2    build parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
out="$here/out"
RUNS="${RUNS:-5}"
LARGE="${LARGE:-1}"
command="RUNS=$RUNS LARGE=$LARGE bench/exact.sh"

if [[ -n "${BUILD:-}" ]]; then
  build="$(cd "$BUILD" && pwd)"
else
  build="$repo/build-bench"
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
    -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
fi
cmake --build "$build" -j"${JOBS:-2}" --target bench_exact bench_subdivide
m="$out/meshes"
mkdir -p "$m"
"$repo/scripts/cgal-meshes.sh" "$m"
for n in bull mech-holes-shark; do
  [[ -s "$m/$n.off" ]] || tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz -C "$m" \
    --strip-components=2 "data/meshes/$n.off"
done
for n in elephant fandisk; do
  [[ -s "$m/$n-s2.ply" ]] ||
    "$build/bench/bench_subdivide" "$m/$n.off" "$m" --levels 2 --format ply >/dev/null
done
/usr/bin/python3 "$here/machine.py" "$build" >"$out/exact-machine.md"

"$build/bench/bench_exact" --runs "$RUNS" "$m/fandisk.off" "$m/bull.off" "$m/mech-holes-shark.off" \
  "$m/elephant-s2.ply" >"$out/exact.jsonl"
if [[ "$LARGE" == 1 ]]; then
  "$build/bench/bench_exact" --runs 1 "$m/fandisk-s2.ply" >>"$out/exact.jsonl"
fi
/usr/bin/python3 "$here/exact_table.py" "$out/exact.jsonl" --machine "$out/exact-machine.md" \
  --command "$command" --doc "$repo/docs/accuracy-results.md" >"$out/exact.md"
cat "$out/exact.md"
