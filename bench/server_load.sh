#!/usr/bin/env bash
# Load test of heatgeo-server with wrk. Per mesh size (icosphere levels 5, 7,
# 8: 10k, 164k, 655k vertices) it reports upload-to-ready time (POST until the
# 201, preparation included) and p50/p99 latency and throughput of
# single-source distance queries at 1, 4 and 16 connections, JSON and binary,
# beside the core's own per-query time measured in the same run
# (bench_server_core), and checks the targets for the ~100k-vertex mesh:
#   JSON   p50 <= 1.5 x core + 10 ms      binary p50 <= 1.2 x core + 3 ms
#
#   bench/server_load.sh --server BIN --core BIN [--out DIR] [--levels "5 7 8"]
#                        [--duration SECONDS] [--connections "1 4 16"]
#
# Results: a table on stdout and DIR/server_load.json (default bench/out).
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
server="" core="" out="$here/out" levels="5 7 8" duration=8 conns="1 4 16"
while [[ $# -gt 0 ]]; do
  case "$1" in
    --server) server=$2; shift 2 ;;
    --core) core=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --levels) levels=$2; shift 2 ;;
    --duration) duration=$2; shift 2 ;;
    --connections) conns=$2; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
[[ -x "$server" && -x "$core" ]] || { echo "need --server and --core binaries" >&2; exit 2; }
command -v wrk >/dev/null || { echo "wrk is not installed" >&2; exit 2; }
py=/usr/bin/python3
mkdir -p "$out"
work=$(mktemp -d)
pid=""
cleanup() { [[ -n "$pid" ]] && kill "$pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$work"; }
trap cleanup EXIT

results="$work/results.jsonl"
: >"$results"
: >"$work/paired.jsonl"
for level in $levels; do
  mesh="$work/ico$level.raw"
  core_json=$("$core" "$level" "$mesh" 30)
  vertices=$(echo "$core_json" | $py -c 'import json,sys; print(json.load(sys.stdin)["vertices"])')
  port=$($py -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
  rm -rf "$work/data"
  # Access logs at warn: the comparison is server overhead, not log I/O.
  "$server" --port "$port" --data-dir "$work/data" --cache-mb 16384 --threads 64 \
    --log-level warn >"$work/server.log" 2>&1 &
  pid=$!
  for _ in $(seq 100); do curl -sf "http://127.0.0.1:$port/readyz" >/dev/null && break; sleep 0.1; done
  upload=$(curl -sS --fail-with-body -o "$work/upload.json" -w '%{time_total}' \
    -H 'Content-Type: application/octet-stream' --data-binary @"$mesh" "http://127.0.0.1:$port/v1/meshes")
  id=$($py -c 'import json,sys; print(json.load(open(sys.argv[1]))["id"])' "$work/upload.json")
  url="http://127.0.0.1:$port/v1/meshes/$id/distance"
  for mode in json binary; do
    for c in $conns; do
      # Let solves queued by the previous run (wrk leaves them behind) finish.
      for _ in $(seq 600); do
        busy=$(curl -sf "http://127.0.0.1:$port/metrics" | awk '/^heatgeo_http_requests_in_flight /{print $2}')
        [[ "${busy%.*}" -le 1 ]] && break
        sleep 0.1
      done
      threads=$(( c < 2 ? 1 : 2 ))
      line=$(HEATGEO_VERTICES=$vertices HEATGEO_BINARY=$([[ $mode == binary ]] && echo 1 || echo 0) \
        wrk -t "$threads" -c "$c" -d "${duration}s" --timeout 30s -s "$here/server_load.lua" "$url" \
        | grep '^{"requests"')
      echo "{\"level\": $level, \"mode\": \"$mode\", \"connections\": $c, \"upload_s\": $upload, \"core\": $core_json, \"wrk\": $line}" >>"$results"
      echo "level $level $mode c=$c: $line" >&2
    done
  done
  # Paired check, robust to a busy machine: per request, the end-to-end time
  # seen by a keep-alive client beside the core's solve time inside that same
  # request (timing.solve_ms, X-Heatgeo-Solve-Ms).
  $py - "$port" "$id" "$vertices" "$level" >>"$work/paired.jsonl" <<'PY'
import http.client, json, statistics, sys, time
port, mid, n, level = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
conn = http.client.HTTPConnection("127.0.0.1", port, timeout=120)
for mode in ("json", "binary"):
    total, solve = [], []
    for i in range(21):
        h = {"Content-Type": "application/json"}
        if mode == "binary":
            h["Accept"] = "application/octet-stream"
        t0 = time.perf_counter()
        conn.request("POST", f"/v1/meshes/{mid}/distance", json.dumps({"sources": [(i * 7919) % n]}), h)
        r = conn.getresponse()
        body = r.read()
        t = (time.perf_counter() - t0) * 1e3
        s = float(r.getheader("X-Heatgeo-Solve-Ms")) if mode == "binary" else json.loads(body)["timing"]["solve_ms"]
        if i:  # the first request warms the connection
            total.append(t); solve.append(s)
    print(json.dumps({"level": level, "vertices": n, "mode": mode, "p50_total_ms": statistics.median(total),
                      "p50_solve_ms": statistics.median(solve)}))
PY
  kill "$pid"; wait "$pid" || true; pid=""
done

$py - "$results" "$out/server_load.json" "$work/paired.jsonl" <<'PY'
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
paired = [json.loads(l) for l in open(sys.argv[3])]
json.dump({"wrk": rows, "paired": paired}, open(sys.argv[2], "w"), indent=2)
print("| vertices | upload→ready s | core prepare ms | core query p50 ms | mode | conns | p50 ms | p99 ms | req/s | errors |")
print("|---|---|---|---|---|---|---|---|---|---|")
for r in rows:
    c, w = r["core"], r["wrk"]
    print(f"| {c['vertices']} | {r['upload_s']:.2f} | {c['prepare_ms']:.0f} | {c['query_ms_p50']:.2f} | {r['mode']} "
          f"| {r['connections']} | {w['p50_ms']:.2f} | {w['p99_ms']:.2f} | {w['rps']:.1f} | {w['errors']} |")
ok = True
targets = [r for r in rows if r["connections"] == 1 and 50_000 <= r["core"]["vertices"] <= 200_000]
for r in targets:
    core = r["core"]["query_ms_p50"]
    limit = 1.5 * core + 10 if r["mode"] == "json" else 1.2 * core + 3
    verdict = "PASS" if r["wrk"]["p50_ms"] <= limit else "FAIL"
    ok &= verdict == "PASS"
    print(f"target {r['mode']:6s} {r['core']['vertices']} vertices: p50 {r['wrk']['p50_ms']:.2f} ms "
          f"<= {limit:.2f} ms (core {core:.2f} ms): {verdict}")
print("paired (same requests, one keep-alive client): end-to-end p50 vs the core's solve p50 inside them")
for p in paired:
    limit = 1.5 * p["p50_solve_ms"] + 10 if p["mode"] == "json" else 1.2 * p["p50_solve_ms"] + 3
    verdict = "PASS" if p["p50_total_ms"] <= limit else "FAIL"
    if 50_000 <= p["vertices"] <= 200_000:
        ok &= verdict == "PASS"
    print(f"paired {p['mode']:6s} {p['vertices']} vertices: p50 {p['p50_total_ms']:.2f} ms <= {limit:.2f} ms "
          f"(solve {p['p50_solve_ms']:.2f} ms): {verdict}")
errors = sum(r["wrk"]["errors"] for r in rows)
print(f"errors: {errors}")
sys.exit(0 if ok and errors == 0 else 1)
PY
