"""The Python client (clients/python) against the real heatgeo-server: uploads,
queries in JSON and binary, with and without numpy, errors as ApiError, and
the bounded retries of 429/503 against a scripted stand-in server. Also that
`pip install ./clients/python` works offline."""

import hashlib
import http.server
import json
import math
import os
import pathlib
import secrets
import subprocess
import sys
import tempfile
import threading
import unittest

HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "server"))
sys.path.insert(0, str(ROOT / "clients" / "python"))

import numpy  # noqa: E402  (deps/debian-packages.txt: python3-numpy)

import heatgeo  # noqa: E402
from heatgeo import _client  # noqa: E402
from harness import Server, concatenate, grid, icosphere, to_obj, to_off  # noqa: E402


def great_circle(verts, s):
    """Analytic geodesic distance on the unit sphere from vertex s."""
    p = verts[s]
    return [math.acos(max(-1.0, min(1.0, sum(a * b for a, b in zip(p, q))))) for q in verts]


class LiveServer(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server().__enter__()
        cls.client = heatgeo.Client(cls.server.url)
        cls.sphere = icosphere(3)
        cls.mesh = cls.client.upload(to_off(cls.sphere))

    @classmethod
    def tearDownClass(cls):
        cls.server.__exit__(None, None, None)

    def test_upload_returns_the_record_and_is_idempotent_across_formats(self):
        self.assertRegex(self.mesh.id, r"^[0-9a-f]{64}$")
        self.assertEqual(self.mesh.vertices, len(self.sphere[0]))
        self.assertEqual(self.mesh.faces, len(self.sphere[1]))
        again = self.client.upload(to_obj(self.sphere), format="obj")
        self.assertEqual(again.id, self.mesh.id)
        self.assertFalse(again.created)
        with tempfile.NamedTemporaryFile(suffix=".off") as f:
            f.write(to_off(self.sphere))
            f.flush()
            self.assertEqual(self.client.upload(f.name).id, self.mesh.id)

    def test_options_give_another_mesh(self):
        other = self.client.upload(to_off(self.sphere), time_factor=2, boundary="neumann")
        self.assertNotEqual(other.id, self.mesh.id)
        self.assertEqual(self.client.mesh(other.id).record["options"]["time_factor"], 2)

    def test_json_distances_follow_great_circles(self):
        d = self.client.distance(self.mesh.id, [0], binary=False)
        self.assertIsInstance(d, list)
        truth = great_circle(self.sphere[0], 0)
        self.assertEqual(d[0], 0.0)
        mean_rel = sum(abs(a - b) / b for a, b in zip(d, truth) if b > 0.3) / sum(
            1 for b in truth if b > 0.3)
        self.assertLess(mean_rel, 0.03)  # level 3: 642 vertices, the method's error is ~1%

    def test_exact_method_gives_edge_lengths_to_neighbours(self):
        # On a convex polyhedron the geodesic between adjacent vertices is their edge.
        verts, faces = self.sphere
        d = self.client.distance(self.mesh.id, [0], binary=False, method="exact")
        neighbours = {v for f in faces if 0 in f for v in f if v != 0}
        for v in neighbours:
            self.assertAlmostEqual(d[v], math.dist(verts[0], verts[v]), delta=1e-12)
        fields = self.client.distance_batch(self.mesh.id, [[0], [3]], binary=False, method="exact")
        self.assertEqual(fields[0], d)
        ends = sorted(neighbours)[:3]
        rows = self.client.table(self.mesh.id, [0] + ends, binary=False, method="exact")
        for j, v in enumerate(ends):
            self.assertAlmostEqual(rows[0][j + 1], math.dist(verts[0], verts[v]), delta=1e-12)
            self.assertAlmostEqual(rows[j + 1][0], rows[0][j + 1], delta=1e-12)
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.distance(self.mesh.id, [0], method="fast")
        self.assertEqual(e.exception.status, 400)

    def test_binary_equals_json_to_float32(self):
        js = self.client.distance(self.mesh.id, [5], binary=False)
        arr = self.client.distance(self.mesh.id, [5], binary=True)
        self.assertIsInstance(arr, numpy.ndarray)
        self.assertEqual(arr.shape, (len(js),))
        for a, b in zip(arr, js):
            self.assertAlmostEqual(float(a), b, delta=1e-6 * max(1.0, b))

    def test_binary_without_numpy_is_a_list(self):
        js = self.client.distance(self.mesh.id, [7], binary=False)
        saved = _client._np
        _client._np = None
        try:
            values = self.client.distance(self.mesh.id, [7])  # default: JSON without numpy
            self.assertEqual(values, js)
            flat = self.client.distance(self.mesh.id, [7], binary=True)
        finally:
            _client._np = saved
        self.assertIsInstance(flat, list)
        for a, b in zip(flat, js):
            self.assertAlmostEqual(a, b, delta=1e-6 * max(1.0, b))

    def test_batch_equals_separate_queries(self):
        sets = [[0], [10, 20], [heatgeo.SurfacePoint(3, (0.2, 0.3, 0.5))]]
        fields = self.client.distance_batch(self.mesh.id, sets, binary=False)
        self.assertEqual(len(fields), 3)
        for s, field in zip(sets, fields):
            single = self.client.distance(self.mesh.id, s, binary=False)
            for a, b in zip(field, single):
                self.assertAlmostEqual(a, b, delta=1e-9 * max(1.0, b))
        arr = self.client.distance_batch(self.mesh.id, sets)
        self.assertEqual(arr.shape, (3, self.mesh.vertices))

    def test_targets_and_surface_points(self):
        full = self.client.distance(self.mesh.id, [0], binary=False)
        at = self.client.distance(self.mesh.id, [0], targets=[4, 9, numpy.int64(11)], binary=False)
        self.assertEqual(at, [full[4], full[9], full[11]])
        corner = self.client.distance(self.mesh.id, [0], targets=[{"face": 0, "bary": [1, 0, 0]}],
                                      binary=False)
        v0 = self.client.geometry(self.mesh.id)[1][0][0]
        self.assertAlmostEqual(corner[0], full[v0], delta=1e-9)

    def test_paths_are_surface_curves_near_great_circles(self):
        verts = self.sphere[0]
        paths = self.client.path(self.mesh.id, 0, [100, 300, {"face": 7, "bary": [1, 1, 1]}, 0])
        self.assertEqual(len(paths), 4)
        for t, p in zip((100, 300), paths):
            truth = great_circle(verts, 0)[t]
            self.assertLess(abs(p["length"] - truth) / truth, 0.02)
            self.assertEqual(p["points"][0]["xyz"], list(verts[0]))
            for a, b in zip(p["points"][-1]["xyz"], verts[t]):
                self.assertAlmostEqual(a, b, places=9)
        self.assertEqual(paths[3]["length"], 0)
        two = concatenate(grid(4, 4), grid(4, 4, offset=(5.0, 0.0, 0.0)))
        m = self.client.upload(to_off(two))
        self.assertEqual(self.client.path(m.id, 0, [30, 24])[0], None)
        # On exact distances: never below them, and on this convex mesh at them.
        exact = self.client.distance(self.mesh.id, [0], method="exact", binary=False)
        for t, p in zip((100, 300), self.client.path(self.mesh.id, 0, [100, 300], method="exact")):
            self.assertGreaterEqual(p["length"], exact[t] * (1 - 1e-9))
            self.assertLessEqual(p["length"], exact[t] * 1.005)
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.path(self.mesh.id, 0, [])
        self.assertEqual(e.exception.status, 400)

    def test_nearest_and_table(self):
        got = self.client.nearest(self.mesh.id, [[0.0, 0.0, 3.0], [0.1, 0.2, 0.1]])
        self.assertEqual(len(got), 2)
        # The icosphere's vertices lie on the unit sphere: a point outside it
        # is at least |p| - 1 away, and the closest point is within the mesh.
        self.assertGreaterEqual(got[0]["distance"], 2.0 - 1e-12)
        self.assertLess(got[0]["distance"], 2.0 + 0.02)
        sources = [0, 10, heatgeo.SurfacePoint(3, (0.2, 0.3, 0.5)), heatgeo.Position(0.0, 0.0, 1.5)]
        targets = [4, 9, 11]
        rows = self.client.table(self.mesh.id, sources, targets, binary=False)
        self.assertEqual(len(rows), 4)
        for s, row in zip(sources, rows):
            single = self.client.distance(self.mesh.id, [s], targets=targets, binary=False)
            for a, b in zip(row, single):
                self.assertAlmostEqual(a, b, delta=1e-9 * max(1.0, b))
        arr = self.client.table(self.mesh.id, sources, targets)
        self.assertEqual(arr.shape, (4, 3))
        self.assertTrue(numpy.allclose(arr, numpy.array(rows), rtol=1e-6, atol=1e-6))
        square = self.client.table(self.mesh.id, [0, 10], binary=False)
        self.assertEqual(len(square), 2)
        self.assertEqual(square[0][0], 0)
        saved = _client._np
        _client._np = None
        try:
            flat = self.client.table(self.mesh.id, sources, targets, binary=True)
        finally:
            _client._np = saved
        self.assertIsInstance(flat, list)
        self.assertEqual(len(flat[0]), 3)
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.table(self.mesh.id, [0], [])
        self.assertEqual((e.exception.status, e.exception.code), (400, "invalid_input"))

    def test_unreachable_is_infinity(self):
        two = concatenate(grid(4, 4), grid(4, 4, offset=(5.0, 0.0, 0.0)))
        m = self.client.upload(to_off(two))
        for binary in (False, True):
            d = list(self.client.distance(m.id, [0], binary=binary))
            self.assertTrue(all(math.isfinite(x) for x in d[:25]))
            self.assertTrue(all(x == math.inf for x in d[25:]))

    def test_geometry_round_trips(self):
        verts, faces = self.client.geometry(self.mesh.id)
        self.assertEqual(len(verts), self.mesh.vertices)
        self.assertEqual(sorted(map(sorted, faces)), sorted(map(sorted, self.sphere[1])))

    def test_errors_carry_status_and_code(self):
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.mesh("0" * 64)
        self.assertEqual((e.exception.status, e.exception.code), (404, "not_found"))
        self.assertTrue(e.exception.request_id)
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.distance(self.mesh.id, [10**6])
        self.assertEqual((e.exception.status, e.exception.code), (422, "out_of_range"))
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.upload(b"OFF\n3 1 0\n0 0 0\n1 0 0\n", format="off")
        self.assertEqual(e.exception.status, 400)
        self.assertIn("invalid", e.exception.code)
        with self.assertRaises(TypeError):
            self.client.distance(self.mesh.id, [1.5])

    def test_list_and_delete(self):
        m = self.client.upload(to_off(grid(3, 3)))
        self.assertIn(m.id, [x.id for x in self.client.meshes()])
        self.client.delete(m.id)
        self.assertNotIn(m.id, [x.id for x in self.client.meshes()])
        with self.assertRaises(heatgeo.ApiError) as e:
            self.client.delete(m.id)
        self.assertEqual(e.exception.status, 404)

    def test_prepare_and_health(self):
        self.assertEqual(self.client.prepare(self.mesh.id)["cache"], "hit")
        self.assertTrue(self.client.healthy())
        self.assertTrue(self.client.ready())
        self.assertFalse(heatgeo.Client("http://127.0.0.1:9", timeout=2).healthy())


class WithKeys(unittest.TestCase):
    def test_api_key_and_rate_limit(self):
        key = "hg_" + secrets.token_urlsafe(32)
        with tempfile.TemporaryDirectory() as tmp:
            keys = pathlib.Path(tmp) / "keys.json"
            keys.write_text(json.dumps({
                "clients": [{"name": "alice", "role": "write",
                             "key_sha256": hashlib.sha256(key.encode()).hexdigest()}],
                "limits": {"alice": {"requests_per_second": 0.5, "burst": 2}}}))
            with Server("--api-keys", str(keys)) as s:
                with self.assertRaises(heatgeo.ApiError) as e:
                    heatgeo.Client(s.url).meshes()
                self.assertEqual(e.exception.status, 401)
                impatient = heatgeo.Client(s.url, api_key=key, retries=0)
                impatient.meshes()
                impatient.meshes()  # the burst is spent
                with self.assertRaises(heatgeo.ApiError) as e:
                    impatient.meshes()
                self.assertEqual(e.exception.status, 429)
                self.assertGreater(e.exception.retry_after, 0)
                # A patient client waits Retry-After and gets through.
                patient = heatgeo.Client(s.url, api_key=key, retries=3, max_retry_wait=5)
                self.assertEqual(patient.meshes(), [])


class AsyncUploads(unittest.TestCase):
    """upload(wait=False), wait_until_ready, and large files taking the
    asynchronous path, against the real server."""

    def test_upload_without_waiting_then_wait_until_ready(self):
        with Server() as s:
            client = heatgeo.Client(s.url)
            sphere = icosphere(4)
            mesh = client.upload(to_off(sphere), wait=False)
            self.assertIn(mesh.state, ("preparing", "ready"))
            self.assertTrue(mesh.created)
            ready = client.wait_until_ready(mesh.id, timeout=60, poll=0.05)
            self.assertEqual((ready.id, ready.state, ready.phase), (mesh.id, "ready", None))
            d = client.distance(mesh.id, [0], binary=False)
            truth = great_circle(sphere[0], 0)
            self.assertLess(max(abs(a - b) for a, b in zip(d, truth)), 0.05)

    def test_large_files_go_asynchronously_and_return_prepared(self):
        saved = _client.ASYNC_UPLOAD_BYTES
        _client.ASYNC_UPLOAD_BYTES = 1  # every file is "large"
        try:
            with Server() as s:
                mesh = heatgeo.Client(s.url).upload(to_off(icosphere(3)))
        finally:
            _client.ASYNC_UPLOAD_BYTES = saved
        self.assertEqual(mesh.state, "ready")
        self.assertTrue(mesh.created)
        # The mesh record (GET), not the synchronous upload's answer.
        self.assertIn("created_at", mesh.record)
        self.assertNotIn("placement", mesh.record)

    def test_a_failed_preparation_raises_its_error(self):
        with Server("--cache-mb", "1") as s:
            client = heatgeo.Client(s.url)
            mesh = client.upload(to_off(icosphere(4)), wait=False)  # solver over 1 MiB
            with self.assertRaises(heatgeo.ApiError) as e:
                client.wait_until_ready(mesh.id, timeout=60, poll=0.05)
            self.assertEqual((e.exception.status, e.exception.code), (413, "too_large"))


class _Preparing(http.server.BaseHTTPRequestHandler):
    """A mesh that never finishes preparing."""

    def do_GET(self):  # noqa: N802 (http.server's name)
        body = json.dumps({"id": "a" * 64, "vertices": 3, "faces": 1, "state": "preparing",
                           "phase": "factorization", "progress": 0.5}).encode()
        self.send_response(200)
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


class WaitTimeout(unittest.TestCase):
    def test_wait_until_ready_gives_up_at_its_timeout(self):
        httpd = http.server.HTTPServer(("127.0.0.1", 0), _Preparing)
        thread = threading.Thread(target=httpd.serve_forever, daemon=True)
        thread.start()
        try:
            client = heatgeo.Client(f"http://127.0.0.1:{httpd.server_address[1]}")
            with self.assertRaises(TimeoutError) as e:
                client.wait_until_ready("a" * 64, timeout=0.3, poll=0.05)
            self.assertIn("factorization", str(e.exception))
        finally:
            httpd.shutdown()
            httpd.server_close()
            thread.join(timeout=10)


class _Scripted(http.server.BaseHTTPRequestHandler):
    """Answers each request with the next status of `script` (then 200)."""

    script = []
    seen = 0

    def do_GET(self):  # noqa: N802 (http.server's name)
        type(self).seen += 1
        status = self.script.pop(0) if self.script else 200
        body = (json.dumps({"error": {"code": "overloaded", "message": "busy"}}) if status >= 400
                else json.dumps({"meshes": [], "count": 0, "cache": {}})).encode()
        self.send_response(status)
        if status >= 400:
            self.send_header("Retry-After", "0")
        self.send_header("Content-Type", "application/json")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def log_message(self, *args):
        pass


class Retries(unittest.TestCase):
    def setUp(self):
        self.httpd = http.server.HTTPServer(("127.0.0.1", 0), _Scripted)
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)
        self.thread.start()
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}"
        _Scripted.seen = 0

    def tearDown(self):
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=10)

    def test_503_and_429_are_retried_then_succeed(self):
        _Scripted.script = [503, 429]
        self.assertEqual(heatgeo.Client(self.url, retries=2).meshes(), [])
        self.assertEqual(_Scripted.seen, 3)

    def test_retries_are_bounded(self):
        _Scripted.script = [503] * 5
        with self.assertRaises(heatgeo.ApiError) as e:
            heatgeo.Client(self.url, retries=2).meshes()
        self.assertEqual((e.exception.status, e.exception.code), (503, "overloaded"))
        self.assertEqual(_Scripted.seen, 3)

    def test_other_errors_are_not_retried(self):
        _Scripted.script = [500]
        with self.assertRaises(heatgeo.ApiError):
            heatgeo.Client(self.url, retries=3).meshes()
        self.assertEqual(_Scripted.seen, 1)


class Install(unittest.TestCase):
    def test_pip_installs_offline(self):
        with tempfile.TemporaryDirectory() as target:
            build = pathlib.Path(target) / "src"
            # A copy of the package, so that no build files land in the tree.
            subprocess.run(["cp", "-r", str(ROOT / "clients" / "python"), str(build)], check=True)
            subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-index",
                            "--no-build-isolation", "--no-deps", "--target",
                            str(pathlib.Path(target) / "site"), str(build)], check=True,
                           env=dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK="1"))
            out = subprocess.run([sys.executable, "-c", "import heatgeo; print(heatgeo.__file__)"],
                                 check=True, capture_output=True, text=True,
                                 env=dict(os.environ, PYTHONPATH=str(pathlib.Path(target) / "site")),
                                 cwd=target)
            self.assertTrue(out.stdout.strip().startswith(str(pathlib.Path(target) / "site")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
