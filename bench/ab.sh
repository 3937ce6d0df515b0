#!/usr/bin/env bash
# A/B check of two builds of heatgeo on the same machine: does a change cost
# speed or move a distance? Each build directory must hold bench/bench_core
# and cli/heatgeo (a build of bench/run.sh's build-bench/ has both).
#
#   bench/ab.sh BUILD_A BUILD_B
#
# 1. Speed: bench_core (heatgeo only) on each mesh of MESHES, ROUNDS rounds,
#    the builds alternating within a round and their order swapped every
#    round; medians over rounds of prepare, single query and batch-of-16 per
#    set, with B/A ratios.
# 2. Distances: the CLI's distances from a few source sets on the accuracy
#    meshes (bench/accuracy.sh's) and generated ones, the largest relative
#    difference between the builds.
#
# Environment:
#   MESHES="elephant-s2 fandisk-s3 elephant-s4"  bench/out/meshes/NAME.ply (made by bench/run.sh)
#   ROUNDS=5  QUERIES=21  PREPARE_REPS=3  BATCH_REPS=3
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
a="$(cd "${1:?usage: ab.sh BUILD_A BUILD_B}" && pwd)"
b="$(cd "${2:?usage: ab.sh BUILD_A BUILD_B}" && pwd)"
meshdir="${MESHDIR:-$here/out/meshes}"
MESHES="${MESHES:-elephant-s2 fandisk-s3 elephant-s4}"
ROUNDS="${ROUNDS:-5}"
QUERIES="${QUERIES:-21}"
PREPARE_REPS="${PREPARE_REPS:-3}"
BATCH_REPS="${BATCH_REPS:-3}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

"$here/../scripts/cgal-meshes.sh" "$meshdir"
for m in $MESHES; do
  [[ -s "$meshdir/$m.ply" ]] || { echo "ab.sh: $meshdir/$m.ply missing (bench/run.sh makes it)" >&2; exit 2; }
done

run_core() {  # build label mesh
  "$1/bench/bench_core" "$meshdir/$3.ply" --no-cgal --exact-max-vertices 0 --queries "$QUERIES" \
    --prepare-reps "$PREPARE_REPS" --batch 16 --batch-reps "$BATCH_REPS" 2>/dev/null |
    sed "s/^{/{\"build\":\"$2\",/" >>"$work/speed.jsonl"
}
for ((r = 0; r < ROUNDS; r++)); do
  for m in $MESHES; do
    echo "== round $((r + 1))/$ROUNDS $m" >&2
    if ((r % 2 == 0)); then
      run_core "$a" A "$m"; run_core "$b" B "$m"
    else
      run_core "$b" B "$m"; run_core "$a" A "$m"
    fi
  done
done

# Distances: every accuracy mesh and the speed meshes (where the threaded and
# far-field paths run), three source sets each (one vertex, another, two
# vertices together), float64 from both builds.
"$a/cli/heatgeo" generate icosphere --level 5 --out "$work/icosphere5.off" 2>/dev/null
"$a/cli/heatgeo" generate torus --level 4 --out "$work/torus4.off" 2>/dev/null
"$a/cli/heatgeo" generate grid --level 5 --out "$work/grid5.off" 2>/dev/null
: >"$work/pairs.txt"
for mesh in "$meshdir"/{elephant,cow,fandisk,blobby_3cc,elephant-with-holes,sphere966,cube_quad}.off \
  "$work"/{icosphere5,torus4,grid5}.off $(for m in $MESHES; do echo "$meshdir/$m.ply"; done); do
  name="$(basename "${mesh%.*}")"
  n="$("$a/cli/heatgeo" info "$mesh" | sed -n 's/.*"vertices": *\([0-9]*\).*/\1/p' | head -1)"
  k=0
  for sources in "--source 0" "--source $((n / 2))" "--source 1 --source $((n - 1))"; do
    for side in a b; do
      build="$a"; [[ $side == b ]] && build="$b"
      # shellcheck disable=SC2086
      "$build/cli/heatgeo" distance "$mesh" $sources --out "$work/$name-$k-$side.bin"
    done
    echo "$name [$sources] $work/$name-$k-a.bin $work/$name-$k-b.bin" >>"$work/pairs.txt"
    k=$((k + 1))
  done
done

/usr/bin/python3 - "$work/speed.jsonl" "$work/pairs.txt" <<'PY'
import json, math, statistics, struct, sys

rows = [json.loads(l) for l in open(sys.argv[1]) if l.strip()]
meshes = []
for r in rows:
    if r["mesh"] not in meshes:
        meshes.append(r["mesh"])
print("| mesh | vertices | prepare ms A / B (B/A) | query ms A / B (B/A) | batch 16 ms/set A / B (B/A) |")
print("|---|---:|---|---|---|")
for m in meshes:
    cells = []
    for key in ("prepare_ms", "query_ms", "batch16_ms_per_set"):
        med = {}
        for side in "AB":
            vals = [r["heatgeo"][key] for r in rows if r["mesh"] == m and r["build"] == side]
            med[side] = statistics.median(vals)
        cells.append(f"{med['A']:.4g} / {med['B']:.4g} ({med['B'] / med['A']:.3f})")
    n = next(r["vertices"] for r in rows if r["mesh"] == m)
    print(f"| {m} | {n:,} | " + " | ".join(cells) + " |")
print(f"\n(medians over {len(rows) // (2 * len(meshes))} rounds per build)\n")

def load(path):
    data = open(path, "rb").read()
    return struct.unpack(f"<{len(data) // 8}d", data)

worst = 0.0
print("| mesh | sources | vertices | max relative difference B vs A |")
print("|---|---|---:|---:|")
for line in open(sys.argv[2]):
    name, rest = line.split(" [", 1)
    sources, paths = rest.split("] ")
    pa, pb = paths.split()
    da, db = load(pa), load(pb)
    assert len(da) == len(db), name
    scale = max((x for x in da if math.isfinite(x)), default=1.0)
    diff = 0.0
    for x, y in zip(da, db):
        if math.isinf(x) or math.isinf(y):
            if x != y:
                diff = math.inf
            continue
        diff = max(diff, abs(x - y) / max(abs(x), 1e-300 + 1e-9 * scale))
    worst = max(worst, diff)
    print(f"| {name} | {sources} | {len(da):,} | {diff:.3g} |")
print(f"\nlargest relative difference: {worst:.3g}")
PY
