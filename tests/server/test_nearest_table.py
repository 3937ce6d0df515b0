"""/nearest and /table over real HTTP: closest points against a brute-force
loop over every face, table rows against single-source /distance queries,
d(a, b) against d(b, a), the binary form, point sources, and the limits.
Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_nearest_table.py"""

import json
import math
import random
import struct
import unittest

from harness import Server, concatenate, grid, icosphere, to_off, validate

SPHERE = icosphere(3)  # 642 vertices, 1280 faces
TWO_PARTS = concatenate(grid(4, 4), grid(3, 3, offset=(5.0, 0.0, 0.0)))
JSON = {"Content-Type": "application/json"}
BINARY = {"Content-Type": "application/json", "Accept": "application/octet-stream"}


def sub(a, b):
    return [a[i] - b[i] for i in range(3)]


def dot(a, b):
    return sum(a[i] * b[i] for i in range(3))


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def segment_distance(p, a, b):
    ab = sub(b, a)
    s = max(0.0, min(1.0, dot(sub(p, a), ab) / dot(ab, ab)))
    return math.dist(p, [a[i] + s * ab[i] for i in range(3)])


def triangle_distance(p, a, b, c):
    """To the plane where p projects inside the triangle, else to the nearest edge."""
    n = cross(sub(b, a), sub(c, a))
    n2 = dot(n, n)
    h = dot(sub(p, a), n) / n2
    q = [p[i] - h * n[i] for i in range(3)]
    if all(dot(cross(sub(v1, v0), sub(q, v0)), n) >= 0 for v0, v1 in ((a, b), (b, c), (c, a))):
        return abs(h) * math.sqrt(n2)
    return min(segment_distance(p, a, b), segment_distance(p, b, c), segment_distance(p, c, a))


def brute_force(mesh, p):
    verts, faces = mesh
    return min(triangle_distance(p, verts[a], verts[b], verts[c]) for a, b, c in faces)


class NearestAndTable(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server("--max-nearest-points", "300", "--max-table-rows", "300",
                            "--max-table-cols", "700", "--max-table-cells", "100000",
                            "--table-chunk", "16").start()
        r = cls.server.upload(to_off(SPHERE))
        assert r.status == 201, r
        cls.sphere = r.json()["id"]
        r = cls.server.upload(to_off(TWO_PARTS))
        assert r.status == 201, r
        cls.two = r.json()["id"]

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def post(self, mesh, what, payload, headers=JSON):
        body = payload if isinstance(payload, str) else json.dumps(payload)
        return self.server.request("POST", f"/v1/meshes/{mesh}/{what}", body, headers)

    def expect_error(self, r, status, code):
        self.assertEqual(r.status, status, r)
        body = r.json()
        validate(body, "error.json")
        self.assertEqual(body["error"]["code"], code, body)
        return body["error"]["message"]

    def test_nearest_matches_brute_force(self):
        rng = random.Random(5)
        points = [[rng.uniform(-2, 2) for _ in range(3)] for _ in range(150)]
        points += [SPHERE[0][v] for v in range(0, 642, 50)]      # on vertices
        points += [[0.0, 0.0, 0.0], [0.0, 0.0, 40.0], [0.3, -0.2, 0.1]]  # center, far, inside
        r = self.post(self.sphere, "nearest", {"points": points})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "nearest_response.json")
        self.assertEqual(len(body["points"]), len(points))
        verts, faces = SPHERE
        for p, got in zip(points, body["points"]):
            truth = brute_force(SPHERE, p)
            self.assertAlmostEqual(got["distance"], truth, delta=1e-12)
            self.assertAlmostEqual(math.dist(p, got["xyz"]), truth, delta=1e-12)
            a, b, c = (verts[i] for i in faces[got["face"]])
            w = got["bary"]
            at = [w[0] * a[k] + w[1] * b[k] + w[2] * c[k] for k in range(3)]
            self.assertLess(math.dist(at, got["xyz"]), 1e-12)

    def test_nearest_bad_input(self):
        r = self.post(self.sphere, "nearest", '{"points": [[NaN, 0, 0]]}')
        self.expect_error(r, 400, "invalid_input")
        message = self.expect_error(self.post(self.sphere, "nearest", '{"points": [[1e999, 0, 0]]}'),
                                    400, "invalid_input")
        self.assertIn("1e999", message)
        self.expect_error(self.post(self.sphere, "nearest", {"points": [[0, 0]]}), 400,
                          "invalid_input")
        self.expect_error(self.post(self.sphere, "nearest", {"points": []}), 400, "invalid_input")
        message = self.expect_error(
            self.post(self.sphere, "nearest", {"points": [[0, 0, 1]] * 301}), 413, "too_large")
        self.assertIn("--max-nearest-points", message)

    def single_row(self, mesh, source, targets):
        r = self.server.distance(mesh, {"sources": [source], "targets": targets})
        self.assertEqual(r.status, 200, r)
        return r.json()["distances"]

    def test_table_rows_equal_single_queries(self):
        sources = [0, 17, {"face": 30, "bary": [0.2, 0.3, 0.5]}, {"point": [0.3, 1.4, -0.2]}]
        sources += list(range(100, 140))  # 44 rows: three chunks of 16
        targets = [5, 9, {"point": [0.0, 0.0, -3.0]}, {"face": 7, "bary": [1, 1, 1]}, 641]
        r = self.post(self.sphere, "table", {"sources": sources, "targets": targets})
        self.assertEqual(r.status, 200, r)
        self.assertEqual(r.headers.get("transfer-encoding"), "chunked")
        self.assertEqual(r.headers.get("x-heatgeo-rows"), str(len(sources)))
        self.assertEqual(r.headers.get("x-heatgeo-cols"), str(len(targets)))
        body = r.json()
        validate(body, "table_response.json")
        self.assertEqual((body["rows"], body["cols"]), (len(sources), len(targets)))
        for i, source in enumerate(sources):
            want = self.single_row(self.sphere, source, targets)
            for got, expect in zip(body["distances"][i], want):
                self.assertAlmostEqual(got, expect, delta=1e-9, msg=f"row {i}")

    def test_table_is_nearly_symmetric(self):
        sources = [0, 40, 200, 333, {"point": [0.1, -0.9, 0.4]}, {"face": 900, "bary": [1, 2, 3]}]
        r = self.post(self.sphere, "table", {"sources": sources})
        self.assertEqual(r.status, 200, r)
        d = r.json()["distances"]
        for i in range(len(sources)):
            self.assertLess(d[i][i], 0.02)
            for j in range(len(sources)):
                # The heat method is not exactly symmetric: within its own
                # error on this mesh, a few percent of the distance plus
                # half an edge (0.12 long here) of smoothing at the source.
                self.assertAlmostEqual(d[i][j], d[j][i], delta=0.03 * d[i][j] + 0.06)
                # The unit sphere's great-circle distance bounds both from below,
                # up to the method's error.
                self.assertLess(d[i][j], math.pi * 1.05)

    def test_table_binary_matches_json(self):
        payload = {"sources": list(range(0, 600, 13)), "targets": list(range(0, 642, 7))}
        js = self.post(self.sphere, "table", payload).json()
        r = self.post(self.sphere, "table", payload, BINARY)
        self.assertEqual(r.status, 200, r)
        self.assertEqual(r.headers.get("content-type"), "application/octet-stream")
        rows, cols = int(r.headers["x-heatgeo-rows"]), int(r.headers["x-heatgeo-cols"])
        self.assertEqual((rows, cols), (js["rows"], js["cols"]))
        self.assertEqual(len(r.body), 4 * rows * cols)
        values = struct.unpack(f"<{rows * cols}f", r.body)
        for i in range(rows):
            for j in range(cols):
                expect = js["distances"][i][j]
                self.assertAlmostEqual(values[i * cols + j], expect, delta=1e-6 * (1 + expect))

    def test_table_unreachable_is_null_and_inf(self):
        payload = {"sources": [0, 30], "targets": [1, 30]}  # 0-24 one part, 25-40 the other
        d = self.post(self.two, "table", payload).json()["distances"]
        self.assertIsNone(d[0][1])
        self.assertIsNone(d[1][0])
        self.assertAlmostEqual(d[0][0], 0.25, delta=0.02)  # one grid edge
        r = self.post(self.two, "table", payload, BINARY)
        values = struct.unpack("<4f", r.body)
        self.assertTrue(math.isinf(values[1]) and math.isinf(values[2]))

    def test_table_bad_input_and_limits(self):
        self.expect_error(self.post(self.sphere, "table", {"sources": [0], "targets": []}), 400,
                          "invalid_input")
        self.expect_error(self.post(self.sphere, "table", {"targets": [0]}), 400, "invalid_input")
        self.expect_error(
            self.post(self.sphere, "table", '{"sources": [{"point": [0, NaN, 0]}]}'), 400,
            "invalid_input")
        message = self.expect_error(
            self.post(self.sphere, "table", {"sources": [{"point": [0, "x", 0]}]}), 400,
            "invalid_input")
        self.assertIn("sources[0].point[1]", message)
        self.expect_error(self.post(self.sphere, "table", {"sources": [0, 642]}), 422,
                          "out_of_range")
        message = self.expect_error(
            self.post(self.sphere, "table", {"sources": list(range(301))}), 413, "too_large")
        self.assertIn("--max-table-rows", message)
        message = self.expect_error(
            self.post(self.sphere, "table", {"sources": [0], "targets": [0] * 701}), 413,
            "too_large")
        self.assertIn("--max-table-cols", message)
        message = self.expect_error(
            self.post(self.sphere, "table", {"sources": list(range(200)),
                                             "targets": list(range(600))}), 413, "too_large")
        self.assertIn("--max-table-cells", message)
        self.expect_error(self.post(self.sphere, "table", {"sources": [0], "extra": 1}), 400,
                          "invalid_input")

    def test_point_sources_in_distance(self):
        r = self.post(self.sphere, "nearest", {"points": [[0.2, 0.1, 1.7]]})
        snapped = r.json()["points"][0]
        as_point = self.server.distance(self.sphere, {"sources": [{"point": [0.2, 0.1, 1.7]}]})
        as_face = self.server.distance(
            self.sphere, {"sources": [{"face": snapped["face"], "bary": snapped["bary"]}]})
        self.assertEqual(as_point.status, 200, as_point)
        self.assertEqual(as_point.json()["distances"], as_face.json()["distances"])
        r = self.server.distance(self.sphere, {"sources": [3], "targets": [{"point": [0, 0, 9]}]})
        self.assertEqual(r.status, 200, r)
        r = self.server.distance(self.sphere, {"sources": [{"point": [0, 0]}]})
        self.expect_error(r, 400, "invalid_input")


if __name__ == "__main__":
    unittest.main(verbosity=2)
