"""Fairness benchmark: does a flooding client starve another one?

A victim client runs single-source queries, one at a time, on a prepared
mesh, in windows that alternate between an idle server and one flooded by
another client: it uploads large meshes (each one new, so each is parsed,
hashed and prepared) and fires 64-set batch queries from several
connections, as fast as the server answers (10 ms pause after a refusal; it
ignores Retry-After). Alternating windows expose both to the same drift of
the machine's load. The victim's p50/p90/p99 under flood are
compared with idle.

Run twice by bench/fairness.sh: with the server's protections (defaults:
niced prepare pool, round-robin slots, per-client bounds), and with them
switched off for the flooder (--prepare-nice 0, no per-client bounds) to show
what they buy. Usage: see bench/fairness.sh."""

import argparse
import http.client
import json
import os
import pathlib
import random
import signal
import subprocess
import sys
import threading
import time

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "server"))
from harness import Server  # noqa: E402


def percentile(values, q):
    s = sorted(values)
    k = min(len(s) - 1, max(0, int(round(q / 100 * (len(s) - 1)))))
    return s[k]


def flood(args):
    """The flooder, in a process of its own: threads until --seconds pass."""
    host, port = args.flood.split(":")
    big = pathlib.Path(args.big_mesh).read_bytes()
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    threading.Timer(args.seconds, stop.set).start()
    counts = {}
    lock = threading.Lock()

    def count(kind, status):
        with lock:
            counts[f"{kind} {status}"] = counts.get(f"{kind} {status}", 0) + 1

    def flood(kind, next_request):
        """Sends next_request()'s (method, path, body, headers) until stopped,
        backing off after a 429 or a closed connection."""
        conn = http.client.HTTPConnection(host, int(port), timeout=120)
        while not stop.is_set():
            try:
                conn.request(*next_request())
                r = conn.getresponse()
                r.read()
                count(kind, r.status)
                if r.status == 429:
                    time.sleep(args.retry_ms / 1e3)
            except (OSError, http.client.HTTPException):
                # A refused upload over 1 MiB is not read: the server closes.
                count(kind, "closed")
                time.sleep(args.retry_ms / 1e3)
                conn.close()
                conn = http.client.HTTPConnection(host, int(port), timeout=120)

    def uploader(k):
        n = 0

        def next_upload():
            nonlocal n
            n += 1
            # A new time_factor is a new mesh ID: parsed, hashed and prepared anew.
            tf = 1 + (k * 100000 + n) * 1e-7
            return ("POST", f"/v1/meshes?time_factor={tf!r}", big,
                    {"Authorization": f"Bearer {args.key}"})

        flood("upload", next_upload)

    def querier(k):
        rng = random.Random(k)

        def next_batch():
            body = json.dumps({"source_sets": [[rng.randrange(args.big_vertices)] for _ in range(64)],
                               "targets": [rng.randrange(args.big_vertices) for _ in range(16)]})
            return ("POST", f"/v1/meshes/{args.big_id}/distance", body,
                    {"Authorization": f"Bearer {args.key}", "Content-Type": "application/json"})

        flood("batch", next_batch)

    threads = [threading.Thread(target=uploader, args=(k,)) for k in range(args.uploaders)]
    threads += [threading.Thread(target=querier, args=(k,)) for k in range(args.queriers)]
    for t in threads:
        t.daemon = True
        t.start()
    # The counts go to a file twice a second: the driver reads the last one
    # after killing this process, whatever state it is in then.
    while not stop.wait(0.5):
        with lock:
            text = json.dumps(counts)
        tmp = args.counts_file + ".tmp"
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, args.counts_file)
    os._exit(0)


def victim_run(server, key, mesh_id, vertices, n, seed):
    rng = random.Random(seed)
    conn = server.connection(timeout=120)
    lat = []
    statuses = {}
    for _ in range(n):
        body = json.dumps({"sources": [rng.randrange(vertices)]})
        t0 = time.perf_counter()
        r = server.request("POST", f"/v1/meshes/{mesh_id}/distance", body,
                           {"Authorization": f"Bearer {key}", "Content-Type": "application/json",
                            "Accept": "application/octet-stream"}, conn=conn)
        lat.append((time.perf_counter() - t0) * 1e3)
        statuses[r.status] = statuses.get(r.status, 0) + 1
        if r.status == 200:
            assert len(r.body) == 4 * vertices, len(r.body)
    conn.close()
    return lat, statuses


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", help="heatgeo-server binary")
    ap.add_argument("--cli", help="heatgeo binary (generates the meshes)")
    ap.add_argument("--protections", choices=["on", "off"], default="on")
    ap.add_argument("--victim-level", type=int, default=6)
    ap.add_argument("--big-level", type=int, default=7)
    ap.add_argument("--queries", type=int, default=150, help="victim queries per window")
    ap.add_argument("--cycles", type=int, default=6, help="idle/flood window pairs")
    ap.add_argument("--uploaders", type=int, default=2)
    ap.add_argument("--queriers", type=int, default=4)
    ap.add_argument("--warmup", type=float, default=3.0,
                    help="seconds of flood before each flood window")
    ap.add_argument("--retry-ms", type=float, default=10.0,
                    help="the flooder's pause after a 429 (it ignores Retry-After)")
    ap.add_argument("--flooder-nice", type=int, default=0,
                    help="nice of the flooder's own process (it shares this machine's CPU)")
    ap.add_argument("--out", default="")
    # flooder mode (internal)
    ap.add_argument("--flood")
    ap.add_argument("--key")
    ap.add_argument("--big-mesh")
    ap.add_argument("--big-id")
    ap.add_argument("--big-vertices", type=int)
    ap.add_argument("--seconds", type=float)
    ap.add_argument("--counts-file")
    args = ap.parse_args()
    if args.flood:
        return flood(args)

    import hashlib
    import secrets
    import tempfile
    os.environ["HEATGEO_SERVER_BIN"] = args.server
    import harness
    harness.SERVER_BIN = args.server
    work = tempfile.TemporaryDirectory(prefix="heatgeo-fairness-")
    wd = pathlib.Path(work.name)
    small, big = wd / "victim.ply", wd / "big.ply"
    subprocess.run([args.cli, "generate", "icosphere", "--level", str(args.victim_level), "--out",
                    str(small)], check=True)
    subprocess.run([args.cli, "generate", "icosphere", "--level", str(args.big_level), "--out",
                    str(big)], check=True)
    keys = {"victim": "hg_" + secrets.token_urlsafe(32), "flood": "hg_" + secrets.token_urlsafe(32)}
    doc = {"clients": [{"name": n, "role": "write",
                        "key_sha256": hashlib.sha256(k.encode()).hexdigest()} for n, k in keys.items()],
           "defaults": {"requests_per_second": 0}}
    extra = []
    if args.protections == "off":
        # The protections off, for the flooder alone: no per-client bounds, and
        # preparations at the queries' priority.
        doc["limits"] = {"flood": {"max_inflight_queries": 0, "max_concurrent_prepares": 0}}
        extra = ["--prepare-nice", "0"]
    (wd / "keys.json").write_text(json.dumps(doc))
    result = {"protections": args.protections, "nproc": os.cpu_count(),
              "loadavg_before": os.getloadavg()}
    with Server("--api-keys", str(wd / "keys.json"), "--log-level", "warn", *extra,
                data_dir=str(wd / "data")) as server:
        def up(who, path):
            r = server.request("POST", "/v1/meshes", path.read_bytes(),
                               {"Authorization": f"Bearer {keys[who]}"}, timeout=300)
            assert r.status == 201, r
            return r.json()

        v = up("victim", small)
        b = up("flood", big)
        result.update(victim_vertices=v["vertices"], big_vertices=b["vertices"])
        victim_run(server, keys["victim"], v["id"], v["vertices"], 20, 0)  # warm-up
        # The machine is shared: external load drifts. Idle and flood windows
        # therefore alternate, so that both see the same drift. The flooder
        # is paused with SIGSTOP, and an idle window starts only once the
        # server has finished every flood request (in flight = this scrape).
        flooder = subprocess.Popen(
            ["nice", "-n", str(args.flooder_nice), sys.executable, __file__, "--flood",
             f"127.0.0.1:{server.port}", "--key", keys["flood"], "--big-mesh", str(big),
             "--big-id", b["id"], "--big-vertices", str(b["vertices"]), "--seconds", "3600",
             "--uploaders", str(args.uploaders), "--queriers", str(args.queriers),
             "--retry-ms", str(args.retry_ms), "--counts-file", str(wd / "counts.json")])
        flooder.send_signal(signal.SIGSTOP)
        idle, flooded = [], []
        st_idle, st_flood = {}, {}
        drain_s = []
        try:
            for cycle in range(args.cycles):
                t0 = time.time()
                while server.metric("heatgeo_http_requests_in_flight") > 1:
                    assert time.time() - t0 < 300, "the server never drained"
                    time.sleep(0.05)
                drain_s.append(time.time() - t0)
                lat, st = victim_run(server, keys["victim"], v["id"], v["vertices"],
                                     args.queries, 2 * cycle)
                idle += lat
                for k, n in st.items():
                    st_idle[k] = st_idle.get(k, 0) + n
                flooder.send_signal(signal.SIGCONT)
                time.sleep(args.warmup)
                lat, st = victim_run(server, keys["victim"], v["id"], v["vertices"],
                                     args.queries, 2 * cycle + 1)
                flooded += lat
                for k, n in st.items():
                    st_flood[k] = st_flood.get(k, 0) + n
                flooder.send_signal(signal.SIGSTOP)
        finally:
            flooder.send_signal(signal.SIGCONT)
            time.sleep(1)  # one more report, with the last window counted
            flooder.kill()
            flooder.wait()
        counts = wd / "counts.json"
        result["flooder_counts"] = json.loads(counts.read_text()) if counts.exists() else "no report"
        result["prepares"] = server.metric("heatgeo_prepare_duration_seconds_count")
        result["drain_seconds"] = drain_s
    result["loadavg_after"] = os.getloadavg()
    for name, lat, st in (("idle", idle, st_idle), ("flood", flooded, st_flood)):
        result[name] = {"n": len(lat), "statuses": st, "p50_ms": percentile(lat, 50),
                        "p90_ms": percentile(lat, 90), "p99_ms": percentile(lat, 99),
                        "max_ms": max(lat)}
    result["p99_ratio"] = result["flood"]["p99_ms"] / result["idle"]["p99_ms"]
    print(json.dumps(result, indent=2))
    if args.out:
        pathlib.Path(args.out).write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
