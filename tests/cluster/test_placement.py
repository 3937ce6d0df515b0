"""How an upload behind a balancer gets prepared (--balancer-url), against a
fake balancer written here: it records the calls and answers as each test
says, so every outcome of POST /v1/meshes/{id}/prepare is exercised: the
owner prepared it, the owner refused it (413), the owner failed (503), and
no balancer at all.
  HEATGEO_SERVER_BIN=build/server/heatgeo-server /usr/bin/python3 tests/cluster/test_placement.py"""

import http.server
import json
import re
import socket
import threading
import unittest

import cluster  # noqa: F401  (puts tests/server on the path)
from harness import Server, grid, icosphere, to_off, validate

PREPARE = re.compile(r"^/v1/meshes/([0-9a-f]{64})/prepare$")


class FakeBalancer:
    def __init__(self):
        self.calls = []
        self.answer = None  # (status, body dict) or a function of the mesh ID
        fake = self

        class Handler(http.server.BaseHTTPRequestHandler):
            def do_POST(self):
                m = PREPARE.match(self.path)
                length = int(self.headers.get("Content-Length") or 0)
                fake.calls.append((self.path, self.rfile.read(length)))
                status, body = fake.answer(m.group(1)) if m else (404, {})
                data = json.dumps(body).encode()
                self.send_response(status)
                self.send_header("Content-Type", "application/json")
                self.send_header("Content-Length", str(len(data)))
                self.end_headers()
                self.wfile.write(data)

            def log_message(self, *args):
                pass

        self.httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.port = self.httpd.server_address[1]
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()

    def close(self):
        self.httpd.shutdown()
        self.httpd.server_close()


def prepare_count(server):
    return server.metric("heatgeo_prepare_duration_seconds_count")


class Placement(unittest.TestCase):
    def setUp(self):
        self.fake = FakeBalancer()
        self.server = Server("--replica-name", "solo", "--balancer-url",
                             f"http://127.0.0.1:{self.fake.port}", "--cache-mb", "1").start()

    def tearDown(self):
        self.assertEqual(self.server.stop(), 0)
        self.server.__exit__(None, None, None)  # removes its data directory
        self.fake.close()

    def stored_files(self):
        return sorted(p.name for p in (self.server.data_dir / "meshes").iterdir())

    def test_owner_prepares_the_upload(self):
        self.fake.answer = lambda mid: (200, {"id": mid, "cache": "miss", "bytes_held": 1234,
                                              "prepare_ms": 5.5, "replica": "owner-7"})
        r = self.server.upload(to_off(icosphere(2)))
        self.assertEqual(r.status, 201, r)
        doc = r.json()
        validate(doc, "upload_response.json")
        self.assertEqual(r.headers["x-heatgeo-replica"], "solo")
        self.assertEqual((doc["placement"], doc["prepared_by"]), ("owner", "owner-7"))
        self.assertEqual((doc["bytes_held"], doc["prepare_ms"]), (1234, 5.5))
        self.assertEqual(self.fake.calls, [(f"/v1/meshes/{doc['id']}/prepare", b"")])
        # The receiving replica stored it and prepared nothing itself.
        self.assertEqual(self.stored_files(), [doc["id"] + ".json", doc["id"] + ".mesh"])
        self.assertEqual(prepare_count(self.server), 0)
        self.assertEqual(self.server.metric("heatgeo_upload_placements_total", via="owner"), 1)
        # Uploaded again: already stored (200), and the owner is asked again,
        # which costs it nothing when it still holds the solver.
        again = self.server.upload(to_off(icosphere(2)))
        self.assertEqual((again.status, again.json()["created"], again.json()["placement"]),
                         (200, False, "owner"))
        self.assertEqual(len(self.fake.calls), 2)
        # This replica can still serve it from the store (failover), once.
        q = self.server.distance(doc["id"], {"sources": [0]})
        self.assertEqual((q.status, q.json()["cache"]), (200, "miss"))
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="reload"), 1)

    def test_owner_refuses_and_nothing_stays_stored(self):
        self.fake.answer = lambda mid: (413, {"error": {"code": "too_large",
                                                        "message": "over the owner's budget"}})
        r = self.server.upload(to_off(icosphere(2)))
        self.assertEqual(r.status, 413, r)
        validate(r.json(), "error.json")
        self.assertEqual(r.json()["error"], {"code": "too_large", "message": "over the owner's budget"})
        self.assertEqual(self.stored_files(), [])
        mid = PREPARE.match(self.fake.calls[0][0]).group(1)
        self.assertEqual(self.server.request("GET", "/v1/meshes/" + mid).status, 404)

    def test_owner_failing_falls_back_to_preparing_here(self):
        self.fake.answer = lambda mid: (503, {"error": {"code": "overloaded", "message": "busy"}})
        r = self.server.upload(to_off(grid(6, 6)))
        self.assertEqual(r.status, 201, r)
        doc = r.json()
        validate(doc, "upload_response.json")
        self.assertEqual((doc["placement"], doc["prepared_by"]), ("fallback", "solo"))
        self.assertGreater(doc["bytes_held"], 0)
        self.assertEqual(self.server.metric("heatgeo_upload_placements_total", via="fallback"), 1)
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="fallback"), 1)
        q = self.server.distance(doc["id"], {"sources": [0]})
        self.assertEqual((q.status, q.json()["cache"]), (200, "hit"))

    def test_prepare_over_the_cache_budget_is_413(self):
        # Stored through a (fake) owner, so this 1 MiB replica never prepared it.
        self.fake.answer = lambda mid: (200, {"id": mid, "cache": "miss", "bytes_held": 1,
                                              "prepare_ms": 1.0, "replica": "big-owner"})
        r = self.server.upload(to_off(icosphere(4)))  # its solver holds well over 1 MiB
        self.assertEqual(r.status, 201, r)
        p = self.server.request("POST", f"/v1/meshes/{r.json()['id']}/prepare")
        self.assertEqual(p.status, 413, p)
        validate(p.json(), "error.json")
        self.assertEqual(p.json()["error"]["code"], "too_large")
        self.assertIn("cache budget", p.json()["error"]["message"])


class NoBalancer(unittest.TestCase):
    def test_unreachable_balancer_falls_back(self):
        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]  # bound, never listening: connections are refused
            with Server("--replica-name", "alone", "--balancer-url", f"http://127.0.0.1:{port}") as server:
                r = server.upload(to_off(grid(5, 5)))
                self.assertEqual(r.status, 201, r)
                self.assertEqual((r.json()["placement"], r.json()["prepared_by"]), ("fallback", "alone"))
                self.assertEqual(server.metric("heatgeo_upload_placements_total", via="fallback"), 1)

    def test_bad_flags_are_refused_at_startup(self):
        url = "expected http://host[:port]"
        name = "a replica name is 1 to 64 of [A-Za-z0-9._-]"
        for args, message in ((["--balancer-url", "https://lb:443"], url),
                              (["--balancer-url", "http://lb/path"], url),
                              (["--balancer-url", "http://lb:99999"], url),
                              (["--replica-name", "a b"], name),
                              (["--replica-name", "x" * 65], name)):
            server = Server(*args)
            try:
                with self.assertRaises(RuntimeError, msg=args):
                    server.start(timeout=5)
                self.assertIn(message, server.read_log(), args)
            finally:
                server.__exit__(None, None, None)


if __name__ == "__main__":
    unittest.main(verbosity=2)
