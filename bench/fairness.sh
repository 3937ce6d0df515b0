#!/usr/bin/env bash
# Fairness benchmark: a victim client's single-source query latency
# on an idle server, then while a flooder uploads large meshes and fires batch
# queries as fast as it can; with the server's protections, then without them
# (for the flooder). Writes bench/out/fairness-{on,off}.json.
#   bench/fairness.sh [--server build/server/heatgeo-server] [--cli build/cli/heatgeo] [fairness.py options]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
server=$here/../build/server/heatgeo-server
cli=$here/../build/cli/heatgeo
args=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --server) server=$2; shift 2 ;;
    --cli) cli=$2; shift 2 ;;
    *) args+=("$1"); shift ;;
  esac
done
mkdir -p "$here/out"
for mode in on off; do
  /usr/bin/python3 "$here/fairness.py" --server "$server" --cli "$cli" --protections "$mode" \
    --out "$here/out/fairness-$mode.json" "${args[@]}"
done
/usr/bin/python3 - "$here/out" <<'PY'
import json, sys, pathlib
out = pathlib.Path(sys.argv[1])
print("| protections | victim vertices | flooder uploads (vertices) | idle p50 / p90 / p99 ms | under flood p50 / p90 / p99 ms | p99 flood / idle | flooder requests (status: count) | load average before, after |")
print("|---|---:|---:|---:|---:|---:|---|---|")
for mode in ("on", "off"):
    r = json.loads((out / f"fairness-{mode}.json").read_text())
    counts = ", ".join(f"{k}: {v}" for k, v in sorted(r["flooder_counts"].items())) \
        if isinstance(r["flooder_counts"], dict) else r["flooder_counts"]
    i, f = r["idle"], r["flood"]
    print(f"| {mode} | {r['victim_vertices']:,} | {r['big_vertices']:,} "
          f"| {i['p50_ms']:.1f} / {i['p90_ms']:.1f} / {i['p99_ms']:.1f} "
          f"| {f['p50_ms']:.1f} / {f['p90_ms']:.1f} / {f['p99_ms']:.1f} | {r['p99_ratio']:.2f}x "
          f"| {counts} | {r['loadavg_before'][0]:.1f}, {r['loadavg_after'][0]:.1f} |")
PY
