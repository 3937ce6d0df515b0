#!/usr/bin/env bash
# Extracts real meshes from Debian's libcgal-demo into DEST: the test
# suite's eight by default, or the files a list names (one a line, '#'
# comments; bench/accuracy-meshes.txt).
#   cgal-meshes.sh DEST
#   cgal-meshes.sh --list FILE DEST
set -euo pipefail
names=(elephant.off cow.off fandisk.off blobby_3cc.off elephant-with-holes.off cube_quad.off
  sphere966.off bull.off)
if [[ "${1:-}" == "--list" ]]; then
  list="${2:?usage: cgal-meshes.sh --list FILE DEST}"
  mapfile -t names < <(sed -e 's/#.*//' -e 's/[[:space:]]//g' "$list" | grep -v '^$')
  shift 2
fi
dest="${1:?usage: cgal-meshes.sh [--list FILE] DEST}"
archive=/usr/share/doc/libcgal-dev/data.tar.gz
mkdir -p "$dest"
members=()
for n in "${names[@]}"; do
  [[ -s "$dest/$n" ]] || members+=("data/meshes/$n")
done
((${#members[@]} == 0)) && exit 0
tar -xzf "$archive" -C "$dest" --strip-components=2 "${members[@]}"
