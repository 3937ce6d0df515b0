#!/usr/bin/env bash
# Point clouds made of real meshes' vertices (clean and with 0.1-spacing
# noise) against CGAL's exact geodesics on the meshes (bench_cloud_accuracy),
# written into the cloud-accuracy block of docs/point-clouds.md, with
# geometry-central's numbers beside them when bench/clouds-peer.sh has run on
# the same clouds since. Accuracy only: the timings it records are not
# compared, so a shared machine does not matter.
#
# Environment: SOURCES=5, JOBS=2; BUILD=DIR runs an existing build tree made
# with HEATGEO_BUILD_BENCH and HEATGEO_WITH_CGAL instead (left as configured).
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
repo="$(dirname "$here")"
build="${BUILD:-$repo/build-bench}"
out="$here/out"
SOURCES="${SOURCES:-5}"
JOBS="${JOBS:-2}"
meshes=(elephant fandisk sphere966 cow elephant-with-holes blobby_3cc bull elk hand)

mkdir -p "$out/meshes"
if [[ -z "${BUILD:-}" ]]; then
  cmake -S "$repo" -B "$build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_TESTS=OFF \
    -DHEATGEO_BUILD_SERVER=OFF -DHEATGEO_BUILD_BENCH=ON -DHEATGEO_WITH_CGAL=ON >/dev/null
fi
cmake --build "$build" -j"$JOBS" --target bench_cloud_accuracy
"$repo/scripts/cgal-meshes.sh" "$out/meshes"
# Two more of the CGAL demo archive's meshes, beyond the test set.
for m in elk hand; do
  [[ -s "$out/meshes/$m.off" ]] || tar -xzf /usr/share/doc/libcgal-dev/data.tar.gz \
    -C "$out/meshes" --strip-components=2 "data/meshes/$m.off"
done
# New clouds: a peer's answers on the previous ones no longer apply.
rm -rf "$out/clouds" "$out/clouds-peer.jsonl"
files=()
for m in "${meshes[@]}"; do files+=("$out/meshes/$m.off"); done
"$build/bench/bench_cloud_accuracy" --out "$out/clouds" --sources "$SOURCES" "${files[@]}" \
  >"$out/clouds.jsonl"
/usr/bin/python3 "$here/machine.py" "$build" >"$out/clouds-machine.md"
/usr/bin/python3 "$here/cloud_accuracy_doc.py" "$out/clouds" --runs "$out/clouds.jsonl" \
  --machine "$out/clouds-machine.md" --command "SOURCES=$SOURCES bench/cloud_accuracy.sh" \
  --json "$out/clouds-accuracy.json"
