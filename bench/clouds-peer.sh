#!/usr/bin/env bash
# geometry-central's PointCloudHeatSolver on the clouds bench/cloud_accuracy.sh
# wrote (bench/out/clouds), beside heatgeo's, in the cloud-accuracy block of
# docs/point-clouds.md. geometry-central is built from its source out of
# tree (bench/peers/), never linked into heatgeo.
#
#   GC_SRC=/path/to/geometry-central bench/clouds-peer.sh   (or: bench/clouds-peer.sh /path)
# The source tree needs its deps/happly submodule; Eigen and SuiteSparse come
# from the system. Environment: JOBS=2.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
out="$here/out"
GC_SRC="${1:-${GC_SRC:-}}"
JOBS="${JOBS:-2}"
if [[ -z "$GC_SRC" || ! -d "$GC_SRC/include/geometrycentral" ]]; then
  echo "usage: GC_SRC=/path/to/geometry-central $0" >&2
  exit 2
fi
if [[ ! -s "$out/clouds.jsonl" ]]; then
  echo "run bench/cloud_accuracy.sh first (no $out/clouds.jsonl)" >&2
  exit 2
fi
build="$repo/build-gc-peer"
cmake -S "$here/peers" -B "$build" -DCMAKE_BUILD_TYPE=Release -DGC_SRC="$GC_SRC" >/dev/null
cmake --build "$build" -j"$JOBS" --target gc_cloud
"$build/gc_cloud" "$out"/clouds/*/ >"$out/clouds-peer.jsonl"
command="SOURCES=$(head -1 "$out/clouds.jsonl" | sed 's/.*"sources": \([0-9]*\).*/\1/') bench/cloud_accuracy.sh && GC_SRC=... bench/clouds-peer.sh"
/usr/bin/python3 "$here/cloud_accuracy_doc.py" "$out/clouds" --runs "$out/clouds.jsonl" \
  --peer "$out/clouds-peer.jsonl" --machine "$out/clouds-machine.md" --command "$command" \
  --json "$out/clouds-accuracy.json"
