#!/usr/bin/env bash
# Builds heatgeo (Release) and starts the service on its embedded default:
# http://127.0.0.1:8080, data in ./heatgeo-data, the web viewer at /. Installs missing Debian
# packages first. Extra arguments go to heatgeo-server (see --help), e.g.
#   scripts/run.sh --port 9000 --data-dir /var/lib/heatgeo
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/scripts/install-deps.sh"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=Release -DHEATGEO_BUILD_SERVER=ON >/dev/null
cmake --build "$root/build" -j"$(nproc)" --target heatgeo-server heatgeo heatgeo_web
exec "$root/build/server/heatgeo-server" "$@"
