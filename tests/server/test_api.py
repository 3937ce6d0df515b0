"""End-to-end tests of heatgeo-server over real HTTP: every endpoint and error
path, responses held against proto/schemas, limits and hardening, cache and
single flight, concurrency. Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_api.py"""

import gzip
import json
import math
import random
import re
import socket
import struct
import threading
import time
import unittest
import zlib
from concurrent.futures import ThreadPoolExecutor

from harness import (Server, accepted_by_server, concatenate, grid, icosphere, openapi, to_obj,
                     to_off, validate, wait_until)

SPHERE = icosphere(2)            # 162 vertices
SPHERE_OFF = to_off(SPHERE)
TWO_PARTS = concatenate(grid(4, 4), grid(3, 3, offset=(5.0, 0.0, 0.0)))  # 25 + 16 vertices
HEX64 = re.compile(r"[0-9a-f]{64}")


def expect_error(test, r, status, code):
    test.assertEqual(r.status, status, r)
    test.assertTrue(r.headers.get("content-type", "").startswith("application/json"), r.headers)
    body = r.json()
    validate(body, "error.json")
    test.assertEqual(body["error"]["code"], code, body)
    test.assertRegex(r.headers.get("x-request-id", ""), r"^[A-Za-z0-9-]{1,64}$")
    return body


class Endpoints(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server("--cors-origins", "https://app.example, https://other.example",
                            "--max-sources", "50", "--max-batch", "4").start()
        r = cls.server.upload(SPHERE_OFF)
        assert r.status == 201, r
        cls.sphere = r.json()

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def test_health_ready_openapi(self):
        for path in ("/healthz", "/readyz"):
            r = self.server.request("GET", path)
            self.assertEqual(r.status, 200)
            validate(r.json(), "status.json")
        r = self.server.request("GET", "/v1/openapi.yaml")
        self.assertEqual(r.status, 200)
        import yaml
        served = yaml.safe_load(r.body)
        self.assertEqual(served, openapi())
        for path in ("/v1/meshes", "/v1/meshes/{id}", "/v1/meshes/{id}/distance", "/healthz",
                     "/readyz", "/metrics", "/v1/openapi.yaml"):
            self.assertIn(path, served["paths"])
        # Every $ref resolves: a component in the document or a schema file.
        from harness import SOURCE_DIR, SCHEMAS

        def walk(node):
            if isinstance(node, dict):
                for k, v in node.items():
                    if k == "$ref":
                        if v.startswith("#/"):
                            target = served
                            for part in v[2:].split("/"):
                                target = target[part]
                        else:
                            self.assertTrue((SOURCE_DIR / "proto" / v).is_file(), v)
                            self.assertIn(v.split("/")[-1], SCHEMAS)
                    else:
                        walk(v)
            elif isinstance(node, list):
                for v in node:
                    walk(v)

        walk(served)

    def test_upload_response(self):
        body = self.sphere
        validate(body, "upload_response.json")
        self.assertTrue(body["created"])
        self.assertEqual(body["vertices"], len(SPHERE[0]))
        self.assertEqual(body["faces"], len(SPHERE[1]))
        self.assertEqual(body["report"]["format"], "off")
        self.assertEqual(body["report"]["topology"]["components"], 1)
        self.assertEqual(body["report"]["topology"]["boundary_edges"], 0)
        self.assertGreater(body["bytes_held"], 0)
        self.assertEqual(body["options"], {"time_factor": 1.0, "boundary": "average",
                                           "laplacian": "auto"})
        # No --balancer-url: prepared here; no --replica-name: no name, no header.
        self.assertEqual((body["placement"], body["prepared_by"]), ("local", None))
        self.assertNotIn("x-heatgeo-replica", self.server.request("GET", "/healthz").headers)

    def test_prepare_endpoint(self):
        mid = self.sphere["id"]
        r = self.server.request("POST", f"/v1/meshes/{mid}/prepare")
        self.assertEqual(r.status, 200, r)
        validate(r.json(), "prepare_response.json")
        self.assertEqual(r.json()["id"], mid)
        self.assertEqual(r.json()["cache"], "hit")  # prepared at upload: nothing to do
        self.assertEqual(r.json()["bytes_held"], self.sphere["bytes_held"])
        self.assertIsNone(r.json()["replica"])
        expect_error(self, self.server.request("POST", "/v1/meshes/" + "ab" * 32 + "/prepare"),
                     404, "not_found")
        expect_error(self, self.server.request("POST", "/v1/meshes/nothex/prepare"), 404, "not_found")
        r = self.server.request("GET", f"/v1/meshes/{mid}/prepare")
        expect_error(self, r, 405, "method_not_allowed")
        self.assertIn("POST", r.headers["allow"])

    def test_same_mesh_same_id_without_preparing(self):
        before = self.server.metric("heatgeo_prepare_duration_seconds_count", reason="upload")
        again = self.server.upload(SPHERE_OFF)
        self.assertEqual(again.status, 200)
        validate(again.json(), "upload_response.json")
        self.assertEqual(again.json()["id"], self.sphere["id"])
        self.assertFalse(again.json()["created"])
        self.assertEqual(again.json()["prepare_ms"], 0)
        self.assertEqual((again.json()["placement"], again.json()["prepared_by"]), ("none", None))
        # The same mesh as OBJ is the same canonical mesh: same ID.
        obj = self.server.upload(to_obj(SPHERE), headers={"Content-Type": "model/obj"})
        self.assertEqual(obj.status, 200, obj)
        self.assertEqual(obj.json()["id"], self.sphere["id"])
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="upload"), before)
        # Other options are another mesh.
        other = self.server.upload(SPHERE_OFF, "?time_factor=2&boundary=neumann")
        self.assertEqual(other.status, 201, other)
        self.assertNotEqual(other.json()["id"], self.sphere["id"])
        self.assertEqual(other.json()["options"], {"time_factor": 2.0, "boundary": "neumann",
                                                   "laplacian": "auto"})
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="upload"), before + 1)
        # So is the other Laplacian.
        cotan = self.server.upload(SPHERE_OFF, "?laplacian=cotan")
        self.assertEqual(cotan.status, 201, cotan)
        validate(cotan.json(), "upload_response.json")
        self.assertNotIn(cotan.json()["id"], (self.sphere["id"], other.json()["id"]))
        self.assertEqual(cotan.json()["options"]["laplacian"], "cotan")
        refined = self.server.upload(SPHERE_OFF, "?laplacian=intrinsic_delaunay_refined")
        self.assertEqual(refined.status, 201, refined)
        validate(refined.json(), "upload_response.json")
        self.assertNotIn(refined.json()["id"], (self.sphere["id"], other.json()["id"],
                                                cotan.json()["id"]))
        self.assertEqual(refined.json()["options"]["laplacian"], "intrinsic_delaunay_refined")
        self.assertEqual(refined.json()["vertices"], self.sphere["vertices"])

    def test_format_selection(self):
        mesh = icosphere(1)
        r = self.server.upload(to_obj(mesh), "?format=obj", {"Content-Type": "application/octet-stream"})
        self.assertIn(r.status, (200, 201), r)
        self.assertEqual(r.json()["report"]["format"], "obj")
        sniffed = self.server.upload(to_off(mesh))  # no Content-Type: sniffed
        self.assertIn(sniffed.status, (200, 201), sniffed)
        self.assertEqual(sniffed.json()["id"], r.json()["id"])
        expect_error(self, self.server.upload(to_off(mesh), "?format=vrml"), 415, "unsupported_format")
        expect_error(self, self.server.upload(to_off(mesh), headers={"Content-Type": "image/png"}),
                     415, "unsupported_format")
        expect_error(self, self.server.upload(b"\x00\x01garbage that is no mesh at all" * 4,
                                              "?format=auto"), 415, "unsupported_format")

    def test_upload_errors(self):
        expect_error(self, self.server.upload(b"OFF\n3 1 0\n0 0 0\n1 0 0\n"), 400, "invalid_input")
        expect_error(self, self.server.upload(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 7\n"),
                     422, "invalid_mesh")
        expect_error(self, self.server.upload(SPHERE_OFF, "?time_factor=-1"), 400, "invalid_input")
        expect_error(self, self.server.upload(SPHERE_OFF, "?time_factor=abc"), 400, "invalid_input")
        expect_error(self, self.server.upload(SPHERE_OFF, "?boundary=robin"), 400, "invalid_input")
        expect_error(self, self.server.upload(SPHERE_OFF, "?laplacian=robust"), 400, "invalid_input")
        expect_error(self, self.server.upload(SPHERE_OFF, "?colour=red"), 400, "invalid_input")
        expect_error(self, self.server.upload(b""), 400, "invalid_input")

    def test_list_and_get(self):
        r = self.server.request("GET", "/v1/meshes")
        self.assertEqual(r.status, 200)
        validate(r.json(), "mesh_list.json")
        self.assertIn(self.sphere["id"], [m["id"] for m in r.json()["meshes"]])
        r = self.server.request("GET", "/v1/meshes/" + self.sphere["id"])
        self.assertEqual(r.status, 200)
        validate(r.json(), "mesh.json")
        self.assertEqual(r.json()["cache"]["state"], "cached")
        self.assertEqual(r.json()["report"], self.sphere["report"])
        expect_error(self, self.server.request("GET", "/v1/meshes/" + "0" * 64), 404, "not_found")
        expect_error(self, self.server.request("GET", "/v1/meshes/not-an-id"), 404, "not_found")

    def test_distance_json(self):
        r = self.server.distance(self.sphere["id"], {"sources": [0]})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "distance_response.json")
        d = body["distances"]
        self.assertEqual(len(d), len(SPHERE[0]))
        self.assertEqual(body["count"], len(d))
        self.assertEqual(d[0], 0)
        self.assertAlmostEqual(body["max_distance"], max(d))
        # The antipode of a vertex on the unit sphere is about pi away.
        self.assertLess(abs(body["max_distance"] - math.pi), 0.15)
        self.assertTrue(all(x >= 0 for x in d))

    def test_point_sources_and_targets(self):
        full = self.server.distance(self.sphere["id"], {"sources": [3, 7]}).json()["distances"]
        targets = [5, 0, 100, {"face": 2, "bary": [0.2, 0.3, 0.5]}]
        r = self.server.distance(self.sphere["id"], {"sources": [3, 7], "targets": targets})
        self.assertEqual(r.status, 200, r)
        validate(r.json(), "distance_response.json")
        at = r.json()["distances"]
        self.assertEqual(r.json()["count"], 4)
        self.assertEqual(at[:3], [full[5], full[0], full[100]])
        a, b, c = SPHERE[1][2]
        expected = 0.2 * full[a] + 0.3 * full[b] + 0.5 * full[c]
        self.assertAlmostEqual(at[3], expected, places=9)
        # A source at a face corner equals the vertex source.
        a0 = SPHERE[1][0][0]
        corner = self.server.distance(self.sphere["id"],
                                      {"sources": [{"face": 0, "bary": [1, 0, 0]}]}).json()
        vertex = self.server.distance(self.sphere["id"], {"sources": [a0]}).json()
        for x, y in zip(corner["distances"], vertex["distances"]):
            self.assertAlmostEqual(x, y, places=6)

    def test_batch(self):
        sets = [[0], [10, 20], [{"face": 5, "bary": [1, 1, 1]}]]
        r = self.server.distance(self.sphere["id"], {"source_sets": sets, "targets": [1, 2, 3]})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "distance_response.json")
        self.assertEqual(len(body["fields"]), 3)
        for s, field in zip(sets, body["fields"]):
            single = self.server.distance(self.sphere["id"], {"sources": s, "targets": [1, 2, 3]})
            for x, y in zip(field["distances"], single.json()["distances"]):
                self.assertAlmostEqual(x, y, places=9)
        b = self.server.distance(self.sphere["id"], {"source_sets": sets},
                                 {"Accept": "application/octet-stream"})
        self.assertEqual(b.headers["x-heatgeo-fields"], "3")
        self.assertEqual(len(b.body), 4 * 3 * len(SPHERE[0]))

    def test_unreachable_null_and_inf(self):
        up = self.server.upload(to_off(TWO_PARTS))
        self.assertIn(up.status, (200, 201), up)
        mid = up.json()["id"]
        self.assertEqual(up.json()["report"]["topology"]["components"], 2)
        r = self.server.distance(mid, {"sources": [0]})
        self.assertEqual(r.status, 200, r)
        validate(r.json(), "distance_response.json")
        d = r.json()["distances"]
        self.assertTrue(all(x is not None for x in d[:25]))
        self.assertTrue(all(x is None for x in d[25:]))
        self.assertAlmostEqual(r.json()["max_distance"], max(d[:25]))
        b = self.server.distance(mid, {"sources": [0]}, {"Accept": "application/octet-stream"})
        self.assertEqual(b.status, 200)
        self.assertEqual(b.headers["content-type"], "application/octet-stream")
        values = struct.unpack(f"<{len(d)}f", b.body)
        self.assertTrue(all(math.isinf(v) and v > 0 for v in values[25:]))
        for x, y in zip(d[:25], values[:25]):
            self.assertEqual(struct.unpack("<f", struct.pack("<f", x))[0], y)
        self.assertEqual(b.headers["x-heatgeo-count"], str(len(d)))

    def test_gzip_responses(self):
        plain = self.server.distance(self.sphere["id"], {"sources": [1]})
        r = self.server.distance(self.sphere["id"], {"sources": [1]}, {"Accept-Encoding": "gzip"})
        self.assertEqual(r.headers.get("content-encoding"), "gzip")
        self.assertIn("Accept-Encoding", r.headers.get("vary", ""))
        self.assertLess(len(r.raw), len(plain.raw))
        # Exactly one layer of gzip, same content.
        self.assertEqual(json.loads(gzip.decompress(r.raw))["distances"], plain.json()["distances"])
        b = self.server.distance(self.sphere["id"], {"source_sets": [[1], [2], [3]]},
                                 {"Accept-Encoding": "gzip", "Accept": "application/octet-stream"})
        self.assertEqual(b.headers.get("content-encoding"), "gzip")
        self.assertEqual(len(gzip.decompress(b.raw)), 3 * 4 * len(SPHERE[0]))
        m = self.server.request("GET", "/metrics", headers={"Accept-Encoding": "gzip"})
        self.assertIn(b"heatgeo_http_requests_total", gzip.decompress(m.raw))

    def test_distance_errors(self):
        mid = self.sphere["id"]
        post = lambda body, h=None: self.server.request(
            "POST", f"/v1/meshes/{mid}/distance", body, h or {"Content-Type": "application/json"})
        expect_error(self, post("{not json"), 400, "invalid_input")
        expect_error(self, post("[1, 2]"), 400, "invalid_input")
        expect_error(self, post("{}"), 400, "invalid_input")
        expect_error(self, post('{"sources": []}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [0], "source_sets": [[1]]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [1.5]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": ["3"]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [0], "extra": 1}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [{"face": 0, "bary": [1, -1, 1]}]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [{"face": 0, "bary": [1, 1]}]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [{"face": 0}]}'), 400, "invalid_input")
        expect_error(self, post('{"sources": [1000000]}'), 422, "out_of_range")
        expect_error(self, post('{"sources": [-1]}'), 422, "out_of_range")
        expect_error(self, post('{"sources": [99999999999]}'), 422, "out_of_range")
        expect_error(self, post('{"sources": [{"face": 100000, "bary": [1, 0, 0]}]}'), 422,
                     "out_of_range")
        expect_error(self, post('{"sources": [0], "targets": [162]}'), 422, "out_of_range")
        expect_error(self, post(json.dumps({"sources": list(range(51))})), 413, "too_large")
        expect_error(self, post(json.dumps({"source_sets": [[0]] * 5})), 413, "too_large")
        expect_error(self, post('{"sources": [0]}', {"Content-Type": "application/xml"}), 415,
                     "unsupported_format")
        expect_error(self, self.server.distance("f" * 64, {"sources": [0]}), 404, "not_found")

    def test_method_and_route_errors(self):
        r = self.server.request("PUT", "/v1/meshes", b"x")
        expect_error(self, r, 405, "method_not_allowed")
        self.assertIn("POST", r.headers["allow"])
        r = self.server.request("GET", f"/v1/meshes/{self.sphere['id']}/distance")
        expect_error(self, r, 405, "method_not_allowed")
        expect_error(self, self.server.request("DELETE", "/healthz"), 405, "method_not_allowed")
        expect_error(self, self.server.request("GET", "/v2/nothing"), 404, "not_found")
        expect_error(self, self.server.request("POST", "/nothing", b"{}"), 404, "not_found")
        # A malformed request line gets a JSON error too.
        # The server may write the head and the body separately: read up to
        # the body's declared length (or the connection's close), not one
        # recv's worth.
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=5) as s:
            s.sendall(b"GARBAGE\r\n\r\n")
            reply = b""
            while True:
                chunk = s.recv(4096)
                reply += chunk
                head, sep, body = reply.partition(b"\r\n\r\n")
                length = re.search(rb"(?im)^content-length:\s*(\d+)", head) if sep else None
                if not chunk or (length and len(body) >= int(length.group(1))):
                    break
        self.assertTrue(reply.startswith(b"HTTP/1.1 400"), reply)
        self.assertIn(b'"invalid_input"', reply)
        self.assertIn(b"X-Request-Id:", reply)

    def test_request_ids(self):
        r = self.server.request("GET", "/healthz", headers={"X-Request-Id": "client-Id-42"})
        self.assertEqual(r.headers["x-request-id"], "client-Id-42")
        for bad in ("has space", "x" * 65, "semi;colon", "new\\nline", "ünïcode"):
            r = self.server.request("GET", "/healthz", headers={"X-Request-Id": bad.encode().decode("latin-1")})
            rid = r.headers["x-request-id"]
            self.assertNotEqual(rid, bad)
            self.assertRegex(rid, r"^[A-Za-z0-9-]{1,64}$")
        a = self.server.request("GET", "/healthz").headers["x-request-id"]
        b = self.server.request("GET", "/healthz").headers["x-request-id"]
        self.assertNotEqual(a, b)
        # Every log line of a request carries its ID.
        self.server.request("GET", "/healthz", headers={"X-Request-Id": "trace-me-7"})
        self.server.wait_log("request_id=trace-me-7")

    def test_cors(self):
        origin = "https://app.example"
        r = self.server.request("GET", "/v1/meshes", headers={"Origin": origin})
        self.assertEqual(r.headers.get("access-control-allow-origin"), origin)
        self.assertIn("X-Request-Id", r.headers.get("access-control-expose-headers", ""))
        self.assertIn("Origin", r.headers.get("vary", ""))
        r = self.server.request("GET", "/v1/meshes", headers={"Origin": "https://evil.example"})
        self.assertNotIn("access-control-allow-origin", r.headers)
        pre = self.server.request("OPTIONS", f"/v1/meshes/{self.sphere['id']}/distance", headers={
            "Origin": origin, "Access-Control-Request-Method": "POST",
            "Access-Control-Request-Headers": "content-type"})
        self.assertEqual(pre.status, 204)
        self.assertEqual(pre.headers.get("access-control-allow-origin"), origin)
        self.assertIn("POST", pre.headers.get("access-control-allow-methods", ""))
        self.assertIn("Content-Type", pre.headers.get("access-control-allow-headers", ""))
        bad = self.server.request("OPTIONS", "/v1/meshes", headers={
            "Origin": "https://evil.example", "Access-Control-Request-Method": "POST"})
        self.assertNotIn("access-control-allow-origin", bad.headers)
        expect_error(self, self.server.request("OPTIONS", "/nowhere"), 404, "not_found")

    def test_delete(self):
        up = self.server.upload(to_off(grid(3, 2)))
        self.assertEqual(up.status, 201, up)
        mid = up.json()["id"]
        files = sorted(p.name for p in (self.server.data_dir / "meshes").glob(mid + ".*"))
        self.assertEqual(files, [mid + ".json", mid + ".mesh"])
        r = self.server.request("DELETE", "/v1/meshes/" + mid)
        self.assertEqual(r.status, 204)
        self.assertEqual(r.body, b"")
        self.assertEqual(list((self.server.data_dir / "meshes").glob(mid + ".*")), [])
        expect_error(self, self.server.request("GET", "/v1/meshes/" + mid), 404, "not_found")
        expect_error(self, self.server.distance(mid, {"sources": [0]}), 404, "not_found")
        expect_error(self, self.server.request("DELETE", "/v1/meshes/" + mid), 404, "not_found")
        self.assertNotIn(mid, [m["id"] for m in self.server.request("GET", "/v1/meshes").json()["meshes"]])

    def test_metrics(self):
        self.server.distance(self.sphere["id"], {"sources": [0]})
        text = self.server.request("GET", "/metrics").body.decode()
        for name in ("heatgeo_http_requests_total", "heatgeo_http_request_duration_seconds_bucket",
                     "heatgeo_cache_hits_total", "heatgeo_cache_misses_total",
                     "heatgeo_cache_evictions_total", "heatgeo_cache_bytes",
                     "heatgeo_prepare_duration_seconds_count", "heatgeo_work_pool_bytes"):
            self.assertIn(name, text)
        self.assertIn('route="/v1/meshes/{id}/distance"', text)
        self.assertGreaterEqual(self.server.metric("heatgeo_http_requests_total",
                                                   route="/v1/meshes/{id}/distance", status="200"), 1)
        self.assertGreater(self.server.metric("heatgeo_cache_hits_total"), 0)
        self.assertGreater(self.server.metric("heatgeo_cache_bytes"), 0)
        # This test's meshes are small: their work matrices come from malloc.
        self.assertEqual(self.server.metric("heatgeo_work_pool_bytes"), 0)
        self.assertIsNone(HEX64.search(text), "a mesh ID leaked into a metric label")


class LimitsAndHardening(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server("--max-upload-bytes", "400000", "--cache-mb", "1", "--max-vertices", "3000",
                            "--threads", "64", "--read-timeout", "2",
                            "--keep-alive-timeout", "1").start()

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def test_declared_length_over_limit(self):
        r = self.server.upload(b"x" * 400001)
        expect_error(self, r, 413, "too_large")

    def test_chunked_body_over_limit(self):
        conn = self.server.connection()
        chunks = (b"OFF\n" + b"0" * 9996 for _ in range(100))  # 1 MB, no Content-Length
        conn.request("POST", "/v1/meshes", body=chunks, encode_chunked=True)
        r = conn.getresponse()
        body = json.loads(r.read())
        self.assertEqual(r.status, 413)
        self.assertEqual(body["error"]["code"], "too_large")
        conn.close()

    def test_compression_bomb(self):
        bomb = gzip.compress(b"0" * 50_000_000)  # 50 MB inflates from ~50 kB
        self.assertLess(len(bomb), 400000)
        t0 = time.time()
        r = self.server.upload(bomb, headers={"Content-Encoding": "gzip"})
        expect_error(self, r, 413, "too_large")
        self.assertLess(time.time() - t0, 5)

    def test_compressed_upload_and_query(self):
        mesh = to_off(icosphere(1))
        r = self.server.upload(gzip.compress(mesh), headers={"Content-Encoding": "gzip"})
        self.assertIn(r.status, (200, 201), r)
        q = self.server.request("POST", f"/v1/meshes/{r.json()['id']}/distance",
                                zlib.compress(b'{"sources": [0]}'),
                                {"Content-Encoding": "deflate", "Content-Type": "application/json"})
        self.assertEqual(q.status, 200, q)
        expect_error(self, self.server.upload(mesh, headers={"Content-Encoding": "compress"}),
                     415, "unsupported_encoding")

    def test_vertex_limit(self):
        body = expect_error(self, self.server.upload(to_off(grid(60, 60))), 413, "too_large")
        self.assertTrue(body["error"]["message"])

    def test_mesh_larger_than_cache_budget(self):
        big = to_off(icosphere(4))  # 2562 vertices: its solver holds well over 1 MiB
        self.assertLess(len(big), 400000)
        r = self.server.upload(big)
        body = expect_error(self, r, 413, "too_large")
        self.assertIn("cache budget", body["error"]["message"])
        listed = self.server.request("GET", "/v1/meshes").json()["meshes"]
        self.assertNotIn(r.headers.get("location", "-"), [m["id"] for m in listed])
        self.assertEqual([m for m in listed if m["vertices"] == 2562], [])

    def test_eviction_and_single_flight_reload(self):
        meshes = [to_off(grid(25, 25, offset=(0.0, 0.0, float(k)))) for k in range(4)]
        ids, sizes = [], []
        for m in meshes:
            r = self.server.upload(m)
            self.assertIn(r.status, (200, 201), r)
            ids.append(r.json()["id"])
            sizes.append(r.json()["bytes_held"])
        budget = 1 << 20
        self.assertGreater(sum(sizes), budget, "meshes too small to force eviction")
        self.assertGreater(self.server.metric("heatgeo_cache_evictions_total"), 0)
        listing = self.server.request("GET", "/v1/meshes").json()
        self.assertLessEqual(listing["cache"]["bytes_held"], budget)
        self.assertEqual(self.server.request("GET", "/v1/meshes/" + ids[0]).json()["cache"]["state"],
                         "on_disk")
        reloads = self.server.metric("heatgeo_prepare_duration_seconds_count", reason="reload")

        def query(_):
            return self.server.distance(ids[0], {"sources": [5]})

        with ThreadPoolExecutor(12) as pool:
            results = list(pool.map(query, range(12)))
        self.assertTrue(all(r.status == 200 for r in results), results)
        self.assertEqual(len({json.dumps(r.json()["distances"]) for r in results}), 1)
        self.assertIn("miss", [r.json()["cache"] for r in results])
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="reload"), reloads + 1)

    def test_concurrent_uploads_prepare_once(self):
        mesh = to_off(grid(9, 7))
        before = self.server.metric("heatgeo_prepare_duration_seconds_count", reason="upload")
        barrier = threading.Barrier(8)

        def up(_):
            barrier.wait()
            return self.server.upload(mesh)

        with ThreadPoolExecutor(8) as pool:
            results = list(pool.map(up, range(8)))
        statuses = sorted(r.status for r in results)
        self.assertEqual(statuses, [200] * 7 + [201], results)
        self.assertEqual(len({r.json()["id"] for r in results}), 1)
        self.assertEqual(self.server.metric("heatgeo_prepare_duration_seconds_count",
                                            reason="upload"), before + 1)

    def test_slow_and_idle_clients_do_not_starve_others(self):
        mesh = self.server.upload(to_off(grid(5, 5))).json()["id"]
        stop = threading.Event()
        socks = []
        # 40 connections that never send anything, 40 that trickle a request
        # one byte at a time, 30 keep-alive connections left idle after a request.
        for _ in range(40):
            socks.append(socket.create_connection(("127.0.0.1", self.server.port)))
        trickle = []
        for _ in range(40):
            s = socket.create_connection(("127.0.0.1", self.server.port))
            s.sendall(b"P")
            trickle.append(s)
        idle = []
        for _ in range(30):
            c = self.server.connection()
            c.request("GET", "/healthz")
            c.getresponse().read()
            idle.append(c)

        def drip():
            msg = b"OST /v1/meshes HTTP/1.1\r\nHost: x\r\n"
            i = 0
            while not stop.is_set() and i < len(msg):
                for s in trickle:
                    try:
                        s.sendall(msg[i:i + 1])
                    except OSError:
                        pass
                i += 1
                stop.wait(0.5)  # the slow pace is what these clients test

        t = threading.Thread(target=drip)
        t.start()
        try:
            # The trickling clients hold server threads while the others ask.
            for s in trickle:
                wait_until(lambda s=s: accepted_by_server(s), "the server to accept a trickling client")
            latencies = []
            for k in range(10):
                t0 = time.time()
                r = self.server.distance(mesh, {"sources": [k]})
                latencies.append(time.time() - t0)
                self.assertEqual(r.status, 200)
            self.assertLess(max(latencies), 1.0, latencies)
            # The server drops clients that stay silent past the read timeout
            # (2 s): each silent socket is closed by its end well before 15 s.
            deadline = time.monotonic() + 15
            for s in socks:
                s.settimeout(max(0.01, deadline - time.monotonic()))
                try:
                    self.assertEqual(s.recv(1), b"", "a silent client got data")
                except socket.timeout:
                    self.fail("a silent client is still connected after 15 s")
                except ConnectionResetError:
                    pass  # closed with a reset: dropped too
        finally:
            stop.set()
            t.join()
            for s in socks + trickle:
                s.close()
            for c in idle:
                c.close()


class Overload(unittest.TestCase):
    def test_503_with_retry_after_when_no_slot_is_free(self):
        with Server("--solve-threads", "1", "--max-queue", "0") as server:
            # Each query is a 16-field batch on 10k vertices: long enough
            # that the 12 simultaneous ones overlap.
            mid = server.upload(to_off(icosphere(5))).json()["id"]
            barrier = threading.Barrier(12)

            def query(k):
                barrier.wait()
                return server.distance(mid, {"source_sets": [[k + j] for j in range(16)]})

            with ThreadPoolExecutor(12) as pool:
                results = list(pool.map(query, range(12)))
            busy = [r for r in results if r.status == 503]
            self.assertTrue(busy, "no request was refused")
            self.assertTrue(any(r.status == 200 for r in results))
            self.assertEqual({r.status for r in results}, {200, 503})
            for r in busy:
                expect_error(self, r, 503, "overloaded")
                self.assertEqual(r.headers.get("retry-after"), "1")
            self.assertGreaterEqual(server.metric("heatgeo_overloaded_total"), len(busy))


class Garbage(unittest.TestCase):
    def test_random_bytes_never_crash_or_hang(self):
        rng = random.Random(5)
        with Server("--max-upload-bytes", "100000") as server:
            mid = server.upload(to_off(icosphere(1))).json()["id"]
            seeds = [to_off(icosphere(1)), to_obj(grid(2, 2)), b'{"sources": [0, {"face": 1, "bary": [1, 2, 3]}]}',
                     b"ply\nformat binary_little_endian 1.0\nelement vertex 3\n"]
            for i in range(150):
                base = bytearray(rng.choice(seeds))
                for _ in range(rng.randint(1, 20)):
                    pos = rng.randrange(len(base))
                    base[pos] = rng.randrange(256)
                if rng.random() < 0.3:
                    base = base[:rng.randrange(len(base))]
                if i % 2:
                    r = server.upload(bytes(base))
                else:
                    r = server.request("POST", f"/v1/meshes/{mid}/distance", bytes(base),
                                       {"Content-Type": "application/json"})
                self.assertIn(r.status, (200, 201, 400, 413, 415, 422), r)
                if r.status >= 400:
                    validate(r.json(), "error.json")
            self.assertEqual(server.request("GET", "/healthz").status, 200)
            # Raw protocol garbage on the socket.
            for junk in (b"\x00" * 1000, b"GET / HTTP/1.1\r\n" + b"X: " + b"a" * 20000 + b"\r\n\r\n",
                         b"POST /v1/meshes HTTP/1.1\r\nContent-Length: -5\r\n\r\n",
                         b"POST /v1/meshes HTTP/1.1\r\nTransfer-Encoding: chunked\r\n\r\nzz\r\n"):
                with socket.create_connection(("127.0.0.1", server.port), timeout=10) as sock:
                    sock.sendall(junk)
                    sock.shutdown(socket.SHUT_WR)
                    sock.recv(65536)
            self.assertEqual(server.request("GET", "/healthz").status, 200)
            self.assertEqual(server.stop(), 0)


class Concurrency(unittest.TestCase):
    def test_many_clients_many_meshes(self):
        with Server("--threads", "64") as server:
            meshes = [to_off(icosphere(3)), to_off(TWO_PARTS), to_off(grid(20, 15))]
            ids = []
            for m in meshes:
                r = server.upload(m)
                self.assertEqual(r.status, 201, r)
                ids.append((r.json()["id"], r.json()["vertices"]))
            rng = random.Random(7)
            jobs = []
            for k in range(320):
                mid, n = ids[k % len(ids)]
                payload = {"sources": rng.sample(range(n), rng.randint(1, 3))}
                binary = k % 3 == 0
                jobs.append((mid, payload, binary))

            def run(job):
                mid, payload, binary = job
                h = {"Accept": "application/octet-stream"} if binary else {}
                r = server.distance(mid, payload, h)
                return r.status, r.body

            baseline = [run(j) for j in jobs]
            self.assertTrue(all(s == 200 for s, _ in baseline))
            with ThreadPoolExecutor(24) as pool:
                parallel = list(pool.map(run, jobs))
            self.assertEqual([s for s, _ in parallel], [200] * len(jobs))
            for (s1, b1), (s2, b2), job in zip(baseline, parallel, jobs):
                if job[2]:
                    self.assertEqual(b1, b2)
                else:
                    self.assertEqual(json.loads(b1)["distances"], json.loads(b2)["distances"])


if __name__ == "__main__":
    unittest.main(verbosity=2)
