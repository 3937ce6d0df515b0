"""Asynchronous uploads (Prefer: respond-async) against the real server: 202
with Location, the mesh's state while it prepares (at least two phases on a
1M-vertex mesh), queries during preparation, a preparation that fails, the
upload surviving a crash right after its 202, and uploads without the header
unchanged. Run: HEATGEO_SERVER_BIN=... HEATGEO_CLI_BIN=... /usr/bin/python3 test_async.py"""

import os
import pathlib
import subprocess
import tempfile
import time
import unittest

from harness import Server, icosphere, to_off, validate

CLI_BIN = os.environ.get("HEATGEO_CLI_BIN", "")
ASYNC = {"Prefer": "respond-async"}
SMALL = to_off(icosphere(3))  # 642 vertices


def poll_states(server, mesh_id, timeout):
    """GETs the mesh until its state is no longer preparing (bounded by
    `timeout` seconds); returns every record seen, the last one settled."""
    seen = []
    deadline = time.monotonic() + timeout
    while True:
        r = server.request("GET", f"/v1/meshes/{mesh_id}")
        assert r.status == 200, r
        record = r.json()
        validate(record, "mesh.json")
        seen.append(record)
        if record["state"] != "preparing":
            return seen
        if time.monotonic() >= deadline:
            raise AssertionError(f"still preparing after {timeout} s: {record}")
        time.sleep(0.05)


def expect_accepted(test, r):
    test.assertEqual(r.status, 202, r)
    test.assertEqual(r.headers.get("preference-applied"), "respond-async")
    body = r.json()
    validate(body, "mesh.json")
    test.assertEqual(r.headers.get("location"), f"/v1/meshes/{body['id']}")
    return body


class AsyncUploads(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # A short request timeout, so that a query meeting a long preparation
        # answers 503 rather than waiting for all of it.
        cls.server = Server("--request-timeout", "2").start()

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def prepares(self):
        return self.server.metric("heatgeo_prepare_duration_seconds_count")

    def test_small_mesh_becomes_ready_and_answers(self):
        body = expect_accepted(self, self.server.upload(SMALL, headers=ASYNC))
        self.assertIn(body["state"], ("preparing", "ready"))
        self.assertTrue(body["created"])
        if body["state"] == "preparing":
            self.assertIn("phase", body)
        last = poll_states(self.server, body["id"], 30)[-1]
        self.assertEqual(last["state"], "ready")
        self.assertNotIn("error", last)
        r = self.server.distance(body["id"], {"sources": [0]})
        self.assertEqual(r.status, 200, r)
        self.assertEqual(r.json()["distances"][0], 0.0)
        listed = self.server.request("GET", "/v1/meshes").json()
        validate(listed, "mesh_list.json")
        self.assertIn("ready", [m["state"] for m in listed["meshes"] if m["id"] == body["id"]])
        # The same mesh again: already prepared, still 202, created false.
        again = expect_accepted(self, self.server.upload(SMALL, headers=ASYNC))
        self.assertEqual((again["id"], again["created"], again["state"]), (body["id"], False, "ready"))

    def test_without_the_header_nothing_changes(self):
        mesh = to_off(icosphere(2))
        for headers in ({}, {"Prefer": "return=minimal"}):
            r = self.server.upload(mesh, headers=headers)
            self.assertIn(r.status, (200, 201), r)
            self.assertNotIn("preference-applied", r.headers)
            validate(r.json(), "upload_response.json")
        record = self.server.request("GET", r.headers["location"]).json()
        self.assertEqual(record["state"], "ready")

    def test_malformed_file_fails_at_once(self):
        r = self.server.upload(b"OFF\n3 1 0\n0 0 0\n1 0 0\n", headers=ASYNC)
        self.assertEqual(r.status, 400, r)
        self.assertEqual(r.json()["error"]["code"], "invalid_input")
        self.assertNotIn("preference-applied", r.headers)

    def test_large_mesh_shows_phases_and_queries_wait_or_503(self):
        self.assertTrue(CLI_BIN, "set HEATGEO_CLI_BIN to the heatgeo binary")
        with tempfile.TemporaryDirectory(prefix="heatgeo-async-") as tmp:
            path = pathlib.Path(tmp) / "grid.ply"
            subprocess.run([CLI_BIN, "generate", "grid", "--level", "8", "--out", str(path)],
                           check=True, capture_output=True)
            prepared_before = self.prepares()
            body = expect_accepted(self, self.server.upload(path.read_bytes(), headers=ASYNC))
        self.assertEqual(body["vertices"], 1025 * 1025)
        self.assertEqual(body["state"], "preparing")
        # A query while it prepares waits up to the request timeout (2 s
        # here), then answers 503 mesh_preparing with Retry-After; it never
        # prepares the mesh a second time.
        r = self.server.distance(body["id"], {"sources": [0]})
        if r.status == 503:
            self.assertEqual(r.json()["error"]["code"], "mesh_preparing", r)
            self.assertGreaterEqual(int(r.headers["retry-after"]), 1)
        else:
            self.assertEqual(r.status, 200, r)
        seen = poll_states(self.server, body["id"], 150)
        self.assertEqual(seen[-1]["state"], "ready", seen[-1])
        phases = {s["phase"] for s in seen if s["state"] == "preparing"}
        self.assertGreaterEqual(len(phases - {"queued", "reading"}), 2, phases)
        progress = [s["progress"] for s in seen if s["state"] == "preparing"]
        self.assertEqual(progress, sorted(progress))
        self.assertEqual(self.prepares() - prepared_before, 1)
        r = self.server.distance(body["id"], {"sources": [0], "targets": [1024]})
        self.assertEqual(r.status, 200, r)
        self.assertAlmostEqual(r.json()["distances"][0], 1.0, delta=0.02)


class FailedPreparation(unittest.TestCase):
    def test_solver_over_the_cache_budget_fails_with_its_error(self):
        mesh = to_off(icosphere(4))  # 2562 vertices: its solver holds well over 1 MiB
        with Server("--cache-mb", "1") as server:
            sync = server.upload(mesh)
            self.assertEqual((sync.status, sync.json()["error"]["code"]), (413, "too_large"), sync)
            body = expect_accepted(self, server.upload(mesh, headers=ASYNC))
            last = poll_states(server, body["id"], 30)[-1]
            self.assertEqual(last["state"], "failed", last)
            self.assertEqual((last["error"]["code"], last["error_status"]), ("too_large", 413))
            self.assertIn("cache budget", last["error"]["message"])
            # Queries get the same error, without preparing it again.
            r = server.distance(body["id"], {"sources": [0]})
            self.assertEqual((r.status, r.json()["error"]["code"]), (413, "too_large"), r)
            # The mesh is kept until deleted.
            self.assertEqual(server.request("DELETE", f"/v1/meshes/{body['id']}").status, 204)


class Durability(unittest.TestCase):
    def test_accepted_upload_survives_a_crash(self):
        with tempfile.TemporaryDirectory(prefix="heatgeo-async-") as data:
            server = Server(data_dir=data).start()
            body = expect_accepted(self, server.upload(to_off(icosphere(5)), headers=ASYNC))
            server.kill9()  # at once: perhaps mid-preparation
            with Server(data_dir=data) as again:
                record = again.request("GET", f"/v1/meshes/{body['id']}").json()
                # Nothing runs after a restart: ready, prepared by the first query.
                self.assertEqual((record["state"], record["cache"]["state"]), ("ready", "on_disk"))
                r = again.distance(body["id"], {"sources": [0]})
                self.assertEqual(r.status, 200, r)
                self.assertEqual(len(r.json()["distances"]), 10242)


if __name__ == "__main__":
    unittest.main(verbosity=2)
