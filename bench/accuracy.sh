#!/usr/bin/env bash
# Accuracy benchmark: builds bench_accuracy in Release (build-bench/) and
# measures every heatgeo variant and CGAL's two heat-method modes against
# exact geodesics (CGAL Surface_mesh_shortest_path) or analytic distances, on
# the libcgal-demo meshes, procedural ones and sliver-heavy versions of each.
# Writes
#   bench/out/accuracy.jsonl        one line per (mesh, variant)
#   bench/out/accuracy-machine.md   the machine, read at run time (bench/machine.py)
#   bench/out/accuracy-list.jsonl   the default settings on every mesh of bench/accuracy-meshes.txt
#   bench/out/accuracy.md           the Markdown tables (bench/accuracy_table.py)
#   bench/out/exact.jsonl           exact geodesics against CGAL's (bench/exact.sh), EXACT=1
#   docs/accuracy-results.md        the generated page: machine, command, tables
#
# Environment:
#   LARGE=0   1: also a ~2.6M-vertex icosphere against great circles, and fandisk
#             subdivided to 1.66M vertices against CGAL's exact distances on the
#             original surface, near and far from the source (heatgeo only: CGAL's
#             heat method does not finish at these sizes in reasonable time).
#             About 10 minutes and 8 GB on 2 cores.
#   EXACT=1   0: skip the exact-geodesics speed comparison (bench/exact.sh: three
#             ~5k meshes and 44k, RUNS=5 each; fandisk subdivided to 104k, one run,
#             where CGAL alone takes about 4 minutes and 11 GB; LARGE_EXACT=0 skips
#             it); it writes its own block at the end of docs/accuracy-results.md
#   LIST=1    0: skip the default settings on the mesh list
#   TABLES=1  0: the mesh list only, rewriting only its block of the page
#             (the variant tables and the exact block stay as they are)
#   EXTRA=    further bench_accuracy arguments (e.g. "--gen sphere:6")
#   JOBS=2    build parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="$repo/build-bench"
out="$here/out"
LARGE="${LARGE:-0}"
EXACT="${EXACT:-1}"
LIST="${LIST:-1}"
TABLES="${TABLES:-1}"
command="EXACT=$EXACT LARGE=$LARGE LIST=$LIST TABLES=$TABLES${EXTRA:+ EXTRA=\"$EXTRA\"} bench/accuracy.sh"

cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"${JOBS:-2}" --target bench_accuracy bench_exact bench_subdivide
mkdir -p "$out/meshes"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
/usr/bin/python3 "$here/machine.py" "$build" >"$out/accuracy-machine.md"
m="$out/meshes"
listed=()
if [[ "$LIST" == 1 ]]; then
  # The default on every listed mesh; CGAL's exact distances are kept in
  # bench/out/truth/ for the next run (they are most of the time).
  "$repo/scripts/cgal-meshes.sh" --list "$here/accuracy-meshes.txt" "$out/list-meshes"
  mapfile -t files < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$here/accuracy-meshes.txt" |
    grep -v '^$' | sed "s|^|$out/list-meshes/|")
  "$build/bench/bench_accuracy" --default-only --truth-cache "$out/truth" "${files[@]}" \
    >"$out/accuracy-list.jsonl"
  listed=(--list "$out/accuracy-list.jsonl" --mesh-list "$here/accuracy-meshes.txt")
  if [[ "$TABLES" == 0 ]]; then
    /usr/bin/python3 "$here/accuracy_table.py" --list-only "$out/accuracy-list.jsonl" \
      --mesh-list "$here/accuracy-meshes.txt" --machine "$out/accuracy-machine.md" \
      --command "$command" --doc "$repo/docs/accuracy-results.md"
    exit 0
  fi
fi
# shellcheck disable=SC2086  # EXTRA is a list of arguments
"$build/bench/bench_accuracy" "$m/elephant.off" "$m/cow.off" "$m/fandisk.off" "$m/blobby_3cc.off" \
  "$m/elephant-with-holes.off" "$m/sphere966.off" "$m/cube_quad.off" \
  --gen sphere:5 --gen torus:96:48 --gen strip:4 ${EXTRA:-} >"$out/accuracy.jsonl"

large=()
if [[ "$LARGE" == 1 ]]; then
  "$build/bench/bench_accuracy" --heatgeo-only --no-slivers --subdivided "$m/fandisk.off:4" \
    --gen sphere:9 >"$out/accuracy-large.jsonl"
  large=(--large "$out/accuracy-large.jsonl")
fi
/usr/bin/python3 "$here/accuracy_table.py" "$out/accuracy.jsonl" "${large[@]}" "${listed[@]}" \
  --machine "$out/accuracy-machine.md" --command "$command" \
  --doc "$repo/docs/accuracy-results.md" >"$out/accuracy.md"

if [[ "$EXACT" == 1 ]]; then
  BUILD="$build" LARGE="${LARGE_EXACT:-1}" "$here/exact.sh" >>"$out/accuracy.md"
fi
cat "$out/accuracy.md"
