"""The load benchmark of bench/server_load.sh through nginx (docker/nginx.conf,
run by tests/cluster/cluster.py): single-source distance queries with wrk
(bench/server_load.lua) on one icosphere per level, in three setups that are
all up at once:

  direct      wrk -> one replica                      (the baseline)
  nginx x1    wrk -> nginx -> that same replica       (what the balancer adds)
  nginx x3    wrk -> nginx -> three replicas sharing one data directory

The machine is shared and its load drifts, so the setups take turns: each
(level, connections) is measured in ROUNDS rounds of the three setups, and
the table gives the median over rounds. The balancer's own latency is also
measured paired: one keep-alive client alternates requests to the replica
and to nginx in front of it, and the median of the per-pair differences is
reported. Then, with three replicas, the failover: SIGKILL the mesh's owner
and time the first successful query through nginx (the next replica on the
ring prepares the mesh from the shared store), restart it and time until
nginx routes back to it. Prepares per replica come from each /metrics.
Results: Markdown tables on stdout and OUT/cluster_load.json.
  bench/cluster_load.sh --server build/server/heatgeo-server [--levels "5 7"]
      [--duration 4] [--rounds 3] [--connections "1 4 16"] [--out bench/out]"""

import argparse
import http.client
import json
import os
import pathlib
import re
import statistics
import subprocess
import sys
import time

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "cluster"))


def wrk(url, vertices, connections, duration):
    env = dict(os.environ, HEATGEO_VERTICES=str(vertices), HEATGEO_BINARY="0")
    out = subprocess.run(["wrk", "-t", str(min(connections, 2)), "-c", str(connections),
                          "-d", f"{duration}s", "--timeout", "30s", "-s", str(HERE / "server_load.lua"), url],
                         env=env, capture_output=True, text=True, check=True).stdout
    return json.loads(re.search(r'^\{"requests".*$', out, re.M).group(0))


def idle(replicas):
    # Let solves that wrk left queued finish before the next run.
    for r in replicas:
        for _ in range(600):
            if r.metric("heatgeo_http_requests_in_flight") <= 1:
                break
            time.sleep(0.1)


def prepares(replicas):
    return {r.name: int(r.metric("heatgeo_prepare_duration_seconds_count")) for r in replicas}


def paired(direct_port, nginx_port, mid, vertices, n=101):
    """Alternating sequential requests, one keep-alive connection to each."""
    conns = {k: http.client.HTTPConnection("127.0.0.1", p, timeout=120)
             for k, p in (("direct", direct_port), ("nginx", nginx_port))}
    times = {"direct": [], "nginx": []}
    for i in range(n + 1):
        body = json.dumps({"sources": [(i * 7919) % vertices]})
        for k in (("direct", "nginx") if i % 2 else ("nginx", "direct")):
            t0 = time.perf_counter()
            conns[k].request("POST", f"/v1/meshes/{mid}/distance", body, {"Content-Type": "application/json"})
            r = conns[k].getresponse()
            r.read()
            assert r.status == 200, r.status
            if i:  # the first pair opens the connections
                times[k].append((time.perf_counter() - t0) * 1e3)
    diffs = [b - a for a, b in zip(times["direct"], times["nginx"])]
    return {"direct_p50_ms": statistics.median(times["direct"]),
            "nginx_p50_ms": statistics.median(times["nginx"]),
            "overhead_p50_ms": statistics.median(diffs)}


def failover(cluster, mid, owner, vertices):
    """SIGKILL the owner; time to the first 200 through nginx; restart it;
    time until nginx routes the mesh back to it."""
    victim = cluster.replica(owner)
    query = {"sources": [1]}
    victim.kill9()
    t0 = time.perf_counter()
    while True:
        r = cluster.nginx.distance(mid, query)
        if r.status == 200:
            break
        time.sleep(0.01)
    failover_s = time.perf_counter() - t0
    takeover, prepare_ms = r.headers["x-heatgeo-replica"], r.json()["timing"]["prepare_ms"]
    victim.start()
    t1 = time.perf_counter()
    while True:
        r = cluster.nginx.distance(mid, query)
        if r.status == 200 and r.headers["x-heatgeo-replica"] == owner:
            break
        time.sleep(0.05)
    return {"vertices": vertices, "owner": owner, "failover_s": failover_s, "takeover": takeover,
            "takeover_prepare_ms": prepare_ms, "return_s": time.perf_counter() - t1,
            "prepares_after": prepares(cluster.replicas)}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--server", required=True)
    ap.add_argument("--levels", default="5 7")
    ap.add_argument("--duration", type=int, default=4)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--connections", default="1 4 16")
    ap.add_argument("--out", default=str(HERE / "out"))
    args = ap.parse_args()
    os.environ["HEATGEO_SERVER_BIN"] = os.path.abspath(args.server)
    from cluster import Cluster  # after HEATGEO_SERVER_BIN is set
    from harness import icosphere, to_off

    conns = [int(c) for c in args.connections.split()]
    common = ("--cache-mb", "16384", "--log-level", "warn")
    rows, pairs, failovers = [], [], []
    for level in (int(x) for x in args.levels.split()):
        mesh = to_off(icosphere(level))
        vertices = 10 * 4 ** level + 2
        one, three = Cluster(1, common).start(), None
        try:
            three = Cluster(3, common).start()
            fronts = {"direct": one.replicas[0], "nginx x1": one.nginx, "nginx x3": three.nginx}
            ups = {}
            for setup in ("nginx x1", "nginx x3"):
                t0 = time.perf_counter()
                up = fronts[setup].upload(mesh)
                assert up.status == 201 and up.json()["placement"] == "owner", up
                ups[setup] = {"id": up.json()["id"], "owner": up.json()["prepared_by"],
                              "upload_s": time.perf_counter() - t0}
            mid = ups["nginx x3"]["id"]
            everyone = one.replicas + three.replicas
            for c in conns:
                runs = {s: [] for s in fronts}
                for k in range(args.rounds):
                    order = list(fronts)[k % 3:] + list(fronts)[:k % 3]
                    for setup in order:
                        idle(everyone)
                        w = wrk(f"{fronts[setup].url}/v1/meshes/{mid}/distance", vertices, c, args.duration)
                        runs[setup].append(w)
                        print(f"level {level} {setup} c={c} round {k}: {w}", file=sys.stderr)
                for setup, ws in runs.items():
                    cluster = three if setup == "nginx x3" else one
                    rows.append({"level": level, "vertices": vertices, "setup": setup, "connections": c,
                                 "p50_ms": statistics.median(w["p50_ms"] for w in ws),
                                 "p99_ms": statistics.median(w["p99_ms"] for w in ws),
                                 "rps": statistics.median(w["rps"] for w in ws),
                                 "errors": sum(w["errors"] for w in ws), "runs": ws,
                                 "prepares": prepares(cluster.replicas)})
            idle(everyone)
            pairs.append({"vertices": vertices, **paired(one.replicas[0].port, one.nginx.port, mid, vertices)})
            print(f"paired: {pairs[-1]}", file=sys.stderr)
            failovers.append(failover(three, mid, ups["nginx x3"]["owner"], vertices))
            print(f"failover: {failovers[-1]}", file=sys.stderr)
        finally:
            one.cleanup()
            if three is not None:
                three.cleanup()

    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "cluster_load.json").write_text(json.dumps({"wrk": rows, "paired": pairs, "failover": failovers},
                                                      indent=2))
    print(f"| vertices | setup | conns | p50 ms | p99 ms | req/s | errors | prepares per replica |")
    print("|---:|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        per = ", ".join(str(v) for v in r["prepares"].values())
        print(f"| {r['vertices']:,} | {r['setup']} | {r['connections']} | {r['p50_ms']:.2f} | "
              f"{r['p99_ms']:.2f} | {r['rps']:.1f} | {r['errors']} | {per} |")
    print("\n| vertices | direct p50 ms | through nginx p50 ms | per-pair difference, median ms |")
    print("|---:|---:|---:|---:|")
    for p in pairs:
        print(f"| {p['vertices']:,} | {p['direct_p50_ms']:.2f} | {p['nginx_p50_ms']:.2f} | "
              f"{p['overhead_p50_ms']:+.2f} |")
    print("\n| vertices | owner killed | first success after | of which prepare | taken over by | "
          "routed back after restart | prepares per replica after |")
    print("|---:|---|---:|---:|---|---:|---|")
    for f in failovers:
        per = ", ".join(f"{k}: {v}" for k, v in f["prepares_after"].items())
        print(f"| {f['vertices']:,} | {f['owner']} | {f['failover_s']:.2f} s | {f['takeover_prepare_ms']:.0f} ms "
              f"| {f['takeover']} | {f['return_s']:.2f} s | {per} |")
    errors = sum(r["errors"] for r in rows)
    print(f"\nerrors: {errors}")
    return 0 if errors == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
