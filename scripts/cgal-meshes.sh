#!/usr/bin/env bash
# Extracts the real test meshes from Debian's libcgal-demo into DEST.
set -euo pipefail
dest="${1:?usage: cgal-meshes.sh DEST}"
archive=/usr/share/doc/libcgal-dev/data.tar.gz
mkdir -p "$dest"
names=(elephant cow fandisk blobby_3cc elephant-with-holes cube_quad sphere966 bull)
members=()
for n in "${names[@]}"; do
  [[ -s "$dest/$n.off" ]] || members+=("data/meshes/$n.off")
done
((${#members[@]} == 0)) && exit 0
tar -xzf "$archive" -C "$dest" --strip-components=2 "${members[@]}"
