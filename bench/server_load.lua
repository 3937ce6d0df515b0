-- wrk script for bench/server_load.sh: single-source distance queries, a
-- different source vertex per request, JSON or float32 (HEATGEO_BINARY=1).
-- done() prints one JSON line with latency percentiles and throughput.
local nverts = tonumber(os.getenv("HEATGEO_VERTICES") or "1")
local binary = os.getenv("HEATGEO_BINARY") == "1"
local counter = 0

wrk.method = "POST"
wrk.headers["Content-Type"] = "application/json"
if binary then wrk.headers["Accept"] = "application/octet-stream" end

function setup(thread)
  thread:set("offset", math.random(0, nverts - 1))
end

function request()
  counter = counter + 1
  local v = ((offset or 0) + counter * 7919) % nverts
  return wrk.format(nil, nil, nil, '{"sources":[' .. v .. ']}')
end

function done(summary, latency, requests)
  local e = summary.errors
  io.write(string.format(
    '{"requests": %d, "duration_s": %.3f, "errors": %d, "p50_ms": %.3f, "p99_ms": %.3f, "rps": %.2f}\n',
    summary.requests, summary.duration / 1e6, e.connect + e.read + e.write + e.status + e.timeout,
    latency:percentile(50) / 1000, latency:percentile(99) / 1000,
    summary.requests / (summary.duration / 1e6)))
end
