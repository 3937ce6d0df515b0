#!/usr/bin/env bash
# Builds the benchmarks in Release (build-bench/), makes large meshes by
# subdividing two real ones, runs bench_core on each size and writes
#   bench/out/core.jsonl           heatgeo beside CGAL Heat_method_3, one line per mesh
#   bench/out/core-variants.jsonl  heatgeo's factorization/ordering choices, larger meshes
#   bench/out/machine.md           the machine, read at run time (bench/machine.py)
#   bench/out/core.md              the Markdown tables (bench/table.py)
#   docs/benchmarks.md             the generated page: machine, command, tables
#   README.md                      its headline table, between the headline markers
# Run it on a quiet machine: the numbers are only as good as the machine is idle.
#
# Environment:
#   MAX_VERTICES=1700000      skip meshes above this size
#   CGAL_MAX_VERTICES=800000  no CGAL Heat_method_3 above this size (flagged in the table):
#                             at 1.66M vertices its constructor (Eigen SimplicialLDLT)
#                             takes over 16 minutes and 8 GB on 2 cores
#   EXACT_MAX_VERTICES=50000  no exact geodesics above this size (time and memory grow ~n^2)
#   QUERIES=21                single-source queries per method (median reported)
#   PREPARE_REPS=9            prepares per method, heatgeo's and CGAL's alternating
#                             (median reported), up to PREPARE_REPS_MAX_VERTICES=200000
#                             vertices, 1 above
#   BATCH_REPS=15             repetitions of each batch (median per set) up to
#                             PREPARE_REPS_MAX_VERTICES vertices, 3 above
#   VARIANTS=1                also time simplicial/supernodal x AMD/METIS, and the cotan
#                             Laplacian, on meshes from 40k vertices (0 to skip)
#   JOBS=2                    build parallelism
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="$repo/build-bench"
out="$here/out"
MAX_VERTICES="${MAX_VERTICES:-1700000}"
CGAL_MAX_VERTICES="${CGAL_MAX_VERTICES:-800000}"
EXACT_MAX_VERTICES="${EXACT_MAX_VERTICES:-50000}"
QUERIES="${QUERIES:-21}"
VARIANTS="${VARIANTS:-1}"
PREPARE_REPS="${PREPARE_REPS:-9}"
PREPARE_REPS_MAX_VERTICES="${PREPARE_REPS_MAX_VERTICES:-200000}"
BATCH_REPS="${BATCH_REPS:-15}"
JOBS="${JOBS:-2}"

# The exact command, every setting spelled out, for the generated page.
command="MAX_VERTICES=$MAX_VERTICES CGAL_MAX_VERTICES=$CGAL_MAX_VERTICES"
command+=" EXACT_MAX_VERTICES=$EXACT_MAX_VERTICES QUERIES=$QUERIES PREPARE_REPS=$PREPARE_REPS"
command+=" PREPARE_REPS_MAX_VERTICES=$PREPARE_REPS_MAX_VERTICES BATCH_REPS=$BATCH_REPS"
command+=" VARIANTS=$VARIANTS bench/run.sh"

mkdir -p "$out"
cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
  -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
cmake --build "$build" -j"$JOBS" --target bench_core bench_subdivide
# Described before the runs, so that the load average is the one they start under.
/usr/bin/python3 "$here/machine.py" "$build" >"$out/machine.md"

mkdir -p "$out/meshes"
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
# elephant: 2.8k vertices -> 11k, 44k, 177k, 710k; fandisk: 6.5k -> 26k, 104k, 414k, 1.66M.
for base in elephant fandisk; do
  if [[ ! -s "$out/meshes/$base-s4.ply" ]]; then
    "$build/bench/bench_subdivide" "$out/meshes/$base.off" "$out/meshes" --levels 1,2,3,4 --format ply
  fi
done

vertices_of() {  # the vertex count in a PLY header
  sed -n 's/^element vertex \([0-9]*\).*/\1/p;/^end_header/q' "$1" | head -1
}
meshes=()
while read -r n path; do
  ((n <= MAX_VERTICES)) && meshes+=("$path")
done < <(for f in "$out"/meshes/*-s[1-4].ply; do echo "$(vertices_of "$f") $f"; done | sort -n)

: >"$out/core.jsonl"
for m in "${meshes[@]}"; do
  echo "== $(basename "$m")" >&2
  # Prepare times are medians of PREPARE_REPS runs per method, and batch
  # times of BATCH_REPS, up to PREPARE_REPS_MAX_VERTICES vertices: small
  # meshes vary most from run to run, and their repetitions are cheap.
  reps=1
  batch_reps=3
  if (($(vertices_of "$m") <= PREPARE_REPS_MAX_VERTICES)); then
    reps="$PREPARE_REPS"
    batch_reps="$BATCH_REPS"
  fi
  "$build/bench/bench_core" "$m" --queries "$QUERIES" --cgal-max-vertices "$CGAL_MAX_VERTICES" \
    --exact-max-vertices "$EXACT_MAX_VERTICES" --prepare-reps "$reps" \
    --batch-reps "$batch_reps" >>"$out/core.jsonl" ||
    echo "bench_core failed on $m" >&2
done

: >"$out/core-variants.jsonl"
if [[ "$VARIANTS" == 1 ]]; then
  for m in "${meshes[@]}"; do
    [[ "$(vertices_of "$m")" -ge 40000 ]] || continue
    for method in simplicial supernodal; do
      for ordering in amd metis; do
        echo "== $(basename "$m") $method $ordering" >&2
        "$build/bench/bench_core" "$m" --no-cgal --exact-max-vertices 0 --queries "$QUERIES" \
          --batch 16 --batch-reps 1 --method "$method" --ordering "$ordering" |
          sed "s/^{/{\"method\":\"$method\",\"ordering\":\"$ordering\",/" >>"$out/core-variants.jsonl" ||
          echo "bench_core failed on $m ($method, $ordering)" >&2
      done
    done
    echo "== $(basename "$m") cotan" >&2
    "$build/bench/bench_core" "$m" --no-cgal --exact-max-vertices 0 --queries "$QUERIES" \
      --batch 16 --batch-reps 1 --laplacian cotan |
      sed 's/^{/{"method":"auto","ordering":"auto",/' >>"$out/core-variants.jsonl" ||
      echo "bench_core failed on $m (cotan)" >&2
  done
fi

/usr/bin/python3 "$here/table.py" "$out/core.jsonl" "$out/core-variants.jsonl" \
  --machine "$out/machine.md" --command "$command" \
  --doc "$repo/docs/benchmarks.md" --readme "$repo/README.md" >"$out/core.md"
cat "$out/core.md"
