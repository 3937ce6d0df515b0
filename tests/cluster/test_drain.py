"""Graceful drain (docs/deployment.md, "Drains and rolling restarts"): on
SIGTERM or SIGINT a replica answers /readyz with 503 for --drain-seconds
while it keeps serving, then closes its listener, finishes the requests in
flight and exits 0. And under continuous query load through nginx with
docker/nginx.conf, restarting every replica in turn (SIGTERM, wait for the
exit, start again) fails no request, and a mesh is prepared again only on
replicas that became its owner (its own owner after the restart, or the
replica that stood in while the owner was away).
  HEATGEO_SERVER_BIN=build/server/heatgeo-server /usr/bin/python3 tests/cluster/test_drain.py"""

import signal
import socket
import threading
import time
import unittest

from cluster import Cluster
from harness import Server, grid, icosphere, to_off

MESHES = [icosphere(3), icosphere(2, radius=2.0), grid(24, 14), icosphere(3, radius=0.7),
          grid(30, 9, width=3.0), icosphere(2, radius=5.0), grid(12, 40), grid(20, 20, width=2.0)]
QUERY = {"sources": [0]}
# nginx.conf's fail_timeout: how long nginx keeps a failed replica out.
FAIL_TIMEOUT_S = 5.0


def refuses(port):
    try:
        socket.create_connection(("127.0.0.1", port), timeout=2).close()
        return False
    except OSError:
        return True


class Drain(unittest.TestCase):
    def drain(self, sig):
        drain_s = 2.0
        with Server("--drain-seconds", str(drain_s)) as server:
            mid = server.upload(to_off(MESHES[0])).json()["id"]
            want = server.distance(mid, QUERY).json()["distances"]
            signalled = time.monotonic()
            server.proc.send_signal(sig)
            # /readyz turns 503 at once; every query is still answered, until
            # the listener closes, and not before the drain has passed.
            statuses, answered = [], 0
            deadline = signalled + drain_s + 10
            while not refuses(server.port) and time.monotonic() < deadline:
                try:
                    statuses.append(server.request("GET", "/readyz").status)
                    r = server.distance(mid, QUERY)
                except (ConnectionError, OSError):
                    break  # the listener closed between the check and the request
                self.assertEqual(r.status, 200)
                self.assertEqual(r.json()["distances"], want)
                answered += 1
            closed = time.monotonic() - signalled
            self.assertTrue(refuses(server.port), "still listening long after the drain")
            self.assertGreaterEqual(closed, drain_s, "closed its listener before the drain ended")
            self.assertGreater(answered, 5)
            # Ready until the signal is handled, then never again.
            first = statuses.index(503)
            self.assertEqual(statuses[first:], [503] * (len(statuses) - first))
            self.assertGreater(len(statuses) - first, 5)
            self.assertEqual(server.proc.wait(15), 0)
            self.assertIn("draining for 2 s", server.log_path.read_text())

    def test_sigterm(self):
        self.drain(signal.SIGTERM)

    def test_sigint(self):
        self.drain(signal.SIGINT)

    def test_a_second_signal_ends_the_drain(self):
        with Server("--drain-seconds", "600") as server:
            server.proc.send_signal(signal.SIGTERM)
            deadline = time.monotonic() + 10
            while server.request("GET", "/readyz").status != 503 and time.monotonic() < deadline:
                pass
            self.assertEqual(server.request("GET", "/readyz").status, 503)
            server.proc.send_signal(signal.SIGTERM)
            self.assertEqual(server.proc.wait(15), 0)


class Load:
    """Threads querying every mesh through nginx in turn, each on its own
    connections, recording (sent, answered, mesh, replica) of each answer
    (monotonic times) and (time, mesh, error) of every failure."""

    def __init__(self, nginx, want, threads=3):
        self.nginx, self.want = nginx, want
        self.stop = threading.Event()
        self.answers, self.failures = [], []
        self.lock = threading.Lock()
        self.threads = [threading.Thread(target=self.run, args=(i,)) for i in range(threads)]

    def run(self, offset):
        ids = list(self.want)
        i = offset
        while not self.stop.is_set():
            mid = ids[i % len(ids)]
            i += 1
            sent = time.monotonic()
            try:
                r = self.nginx.distance(mid, QUERY)
                ok = r.status == 200 and r.json()["distances"] == self.want[mid]
                by = r.headers.get("x-heatgeo-replica")
                outcome = (sent, time.monotonic(), mid, by) if ok else (time.monotonic(), mid, r)
            except Exception as e:  # noqa: BLE001 (a failure of any kind is recorded)
                ok, outcome = False, (time.monotonic(), mid, repr(e))
            with self.lock:
                (self.answers if ok else self.failures).append(outcome)

    def wait(self, condition, timeout, what):
        """Until condition(answers so far) holds, checked on each new answer."""
        deadline = time.monotonic() + timeout
        seen = -1
        while time.monotonic() < deadline:
            with self.lock:
                answers = list(self.answers)
            if len(answers) != seen:
                seen = len(answers)
                if condition(answers):
                    return
            time.sleep(0.01)
        raise AssertionError(f"timed out waiting for {what}")

    def __enter__(self):
        for t in self.threads:
            t.start()
        return self

    def __exit__(self, *exc):
        self.stop.set()
        for t in self.threads:
            t.join()


class RollingRestart(unittest.TestCase):
    def test_zero_failed_requests(self):
        with Cluster(3, extra_args=("--drain-seconds", "1")) as cluster:
            nginx = cluster.nginx
            owner, want = {}, {}
            # The ring's members are the test's random ports, so which
            # replica owns what varies: more meshes until each owns some.
            extra = (grid(9 + i, 7) for i in range(40))
            for mesh in MESHES + list(extra):
                if len(owner) >= len(MESHES) and len(set(owner.values())) == 3:
                    break
                doc = nginx.upload(to_off(mesh)).json()
                owner[doc["id"]] = doc["prepared_by"]
                want[doc["id"]] = nginx.distance(doc["id"], QUERY).json()["distances"]
            self.assertEqual(len(set(owner.values())), 3, "every replica owns a mesh")
            away = {}  # replica -> (SIGTERM time, ready again time)
            with Load(nginx, want) as load:
                for r in cluster.replicas:
                    before = len(load.answers)
                    load.wait(lambda a: len(a) >= before + 20, 30, "queries to flow")
                    signalled = time.monotonic()
                    self.assertEqual(r.stop(), 0, r.name)
                    r.start()
                    ready = time.monotonic()
                    away[r.name] = (signalled, ready)
                    # As a StatefulSet's minReadySeconds does (docker/k8s/base):
                    # the next replica goes only once nginx routes to this one
                    # again, so that never all of them are out of its rotation.
                    load.wait(lambda a, name=r.name, t0=ready: any(by == name and t > t0 for _, t, _, by in a),
                              FAIL_TIMEOUT_S + 15, f"nginx to route to {r.name} again")
                # Until nginx routes every mesh to its owner again (it retries
                # a failed replica after fail_timeout).
                back = time.monotonic()

                def home(answers):
                    last = {mid: by for _, t, mid, by in answers if t > back}
                    return all(last.get(mid) == owner[mid] for mid in owner)
                load.wait(home, FAIL_TIMEOUT_S + 15, "every mesh answered by its owner")
            self.assertEqual(load.failures, [])
            self.assertGreater(len(load.answers), 100)
            # Every answer came from the owner, or from a stand-in while the
            # owner was away: from its SIGTERM until nginx had it back.
            # nginx keeps a failed replica out for fail_timeout, counted in
            # whole seconds from its last failure (a second either side: up
            # to 2 s more), which is up to a second before the replica is
            # back; then it sends the replica one request, and the others go
            # to the stand-in until that one is answered, which is the
            # owner's first query of a mesh it loads again from the shared
            # store (3.2 s on a loaded machine). The bound holds the time
            # sent, not the time answered, which a loaded machine can delay.
            def owner_back(name):
                ready = away[name][1]
                returned = min((t for _, t, _, by in load.answers if by == name and t > ready),
                               default=ready)
                return max(ready + FAIL_TIMEOUT_S + 3, returned)
            window_end = {r.name: owner_back(r.name) for r in cluster.replicas}
            served_since_restart = {r.name: set() for r in cluster.replicas}
            for sent, t, mid, by in load.answers:
                if by != owner[mid]:
                    start, back = away[owner[mid]]
                    self.assertTrue(start <= t and sent <= window_end[owner[mid]],
                                    (mid, by, sent - start, t - start, back - start,
                                     window_end[owner[mid]] - start))
                if t > away[by][1]:
                    served_since_restart[by].add(mid)
            # Each replica prepared, since its restart, exactly the meshes it
            # served since then: once each, nothing it did not become owner of
            # (its own, or one whose owner was out of nginx's rotation after
            # this replica was back: the window checked above, which can
            # outlast the wait for nginx to route to the owner again).
            for r in cluster.replicas:
                total = sum(r.metric("heatgeo_prepare_duration_seconds_count", reason=reason)
                            for reason in ("upload", "reload", "prepare", "fallback"))
                self.assertEqual(total, len(served_since_restart[r.name]), r.name)
                ready = away[r.name][1]
                self.assertLessEqual(served_since_restart[r.name],
                                     {m for m in owner if owner[m] == r.name} |
                                     {m for m in owner if window_end[owner[m]] > ready}, r.name)


if __name__ == "__main__":
    unittest.main(verbosity=2)
