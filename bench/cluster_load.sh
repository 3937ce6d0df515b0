#!/usr/bin/env bash
# Load benchmark through nginx against 1 and 3 replicas, the balancer's
# overhead, the failover time and the prepare count (bench/cluster_load.py).
#   bench/cluster_load.sh --server build/server/heatgeo-server [--levels "5 7"] [--rounds 3]
#                         [--duration 4] [--connections "1 4 16"] [--out bench/out]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
command -v wrk >/dev/null || { echo "wrk is not installed" >&2; exit 2; }
command -v nginx >/dev/null || [[ -x /usr/sbin/nginx ]] || { echo "nginx is not installed" >&2; exit 2; }
exec /usr/bin/python3 "$here/cluster_load.py" "$@"
