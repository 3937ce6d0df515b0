"""/table with "method": "exact" over real HTTP: rows against /distance's
exact rows, Euclidean distances on a flat grid (analytic truth), the
invariants of a metric on a curved closed surface (zero diagonal,
d(a, b) = d(b, a), the triangle inequality), unreachable targets, the binary
form, and the exact method's own limits.
Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_exact_table.py"""

import json
import math
import struct
import unittest

from harness import Server, concatenate, grid, icosphere, to_off, validate

JSON = {"Content-Type": "application/json"}
BINARY = {"Content-Type": "application/json", "Accept": "application/octet-stream"}


def bumpy_sphere():
    """An icosphere pushed in and out: saddles and convex vertices."""
    verts, faces = icosphere(2)  # 162 vertices
    out = []
    for x, y, z in verts:
        r = 1 + 0.25 * math.sin(3 * x) * math.cos(2 * y) + 0.1 * z * z
        out.append([r * x, r * y, r * z])
    return out, faces


BUMPY = bumpy_sphere()
FLAT = grid(12, 9, width=3.0, height=2.0)  # 130 vertices in the plane z = 0
TWO_PARTS = concatenate(grid(3, 3), grid(2, 2, offset=(4.0, 0.0, 0.0)))


class ExactTable(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server("--max-table-rows", "200", "--table-chunk", "8",
                            "--exact-max-vertices", "500").start()
        cls.ids = {}
        for name, mesh in (("bumpy", BUMPY), ("flat", FLAT), ("two", TWO_PARTS)):
            r = cls.server.upload(to_off(mesh))
            assert r.status == 201, r
            cls.ids[name] = r.json()["id"]

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def table(self, mesh, payload, headers=JSON):
        return self.server.request("POST", f"/v1/meshes/{self.ids[mesh]}/table",
                                   json.dumps(payload), headers)

    def exact_table(self, mesh, sources, targets=None):
        payload = {"sources": sources, "method": "exact"}
        if targets is not None:
            payload["targets"] = targets
        r = self.table(mesh, payload)
        self.assertEqual(r.status, 200, r)
        self.assertEqual(r.headers.get("x-heatgeo-method"), "exact")
        body = r.json()
        validate(body, "table_response.json")
        self.assertEqual(body["method"], {"name": "exact", "chosen_by": "request"})
        return body["distances"]

    def test_rows_equal_exact_distance_rows(self):
        sources = [0, 17, {"face": 30, "bary": [0.2, 0.3, 0.5]}, {"point": [0.1, 1.2, -0.3]}]
        sources += list(range(60, 80))  # 24 rows: three chunks of 8
        targets = [5, 9, {"face": 7, "bary": [1, 1, 1]}, {"point": [0.0, 0.0, -2.0]}, 161]
        d = self.exact_table("bumpy", sources, targets)
        self.assertEqual(len(d), len(sources))
        for i, source in enumerate(sources):
            r = self.server.distance(self.ids["bumpy"], {"sources": [source], "targets": targets,
                                                         "method": "exact"})
            self.assertEqual(r.status, 200, r)
            for got, want in zip(d[i], r.json()["distances"]):
                self.assertAlmostEqual(got, want, delta=1e-12 * want, msg=f"row {i}")

    def test_flat_grid_rows_are_euclidean(self):
        verts = FLAT[0]
        sources = [0, 6, 64, 129, 77]
        targets = list(range(0, 130, 3))
        d = self.exact_table("flat", sources, targets)
        for i, s in enumerate(sources):
            for j, t in enumerate(targets):
                want = math.dist(verts[s], verts[t])
                self.assertAlmostEqual(d[i][j], want, delta=1e-9 * max(want, 1e-300),
                                       msg=f"{s} -> {t}")

    def test_metric_invariants_on_a_curved_surface(self):
        vs = list(range(0, 162, 9))  # 18 vertices, rows and columns alike
        d = self.exact_table("bumpy", vs)
        n = len(vs)
        for i in range(n):
            self.assertEqual(d[i][i], 0.0)
            for j in range(n):
                if i != j:
                    self.assertGreater(d[i][j], 0.0)
                # Straight lines through the solid are never longer.
                self.assertGreaterEqual(d[i][j] * (1 + 1e-12),
                                        math.dist(BUMPY[0][vs[i]], BUMPY[0][vs[j]]))
                self.assertAlmostEqual(d[i][j], d[j][i], delta=1e-9 * d[i][j])
                for k in range(n):
                    self.assertLessEqual(d[i][k], (d[i][j] + d[j][k]) * (1 + 1e-9))

    def test_unreachable_targets_are_null(self):
        # Vertices 0-15 are the first grid, 16-24 the second.
        d = self.exact_table("two", [0, 17], [1, 15, 17, 20])
        self.assertGreater(d[0][0], 0)
        self.assertGreater(d[0][1], 0)
        self.assertEqual(d[0][2:], [None, None])
        self.assertEqual(d[1][:2], [None, None])
        self.assertEqual(d[1][2], 0.0)
        self.assertGreater(d[1][3], 0)

    def test_binary_matches_json(self):
        payload = {"sources": list(range(0, 130, 11)), "targets": list(range(0, 130, 5)),
                   "method": "exact"}
        js = self.table("flat", payload).json()["distances"]
        r = self.table("flat", payload, BINARY)
        self.assertEqual(r.status, 200, r)
        self.assertEqual(r.headers.get("x-heatgeo-method"), "exact")
        rows, cols = int(r.headers["x-heatgeo-rows"]), int(r.headers["x-heatgeo-cols"])
        values = struct.unpack(f"<{rows * cols}f", r.body)
        for i in range(rows):
            for j in range(cols):
                self.assertAlmostEqual(values[i * cols + j], js[i][j], delta=1e-6 * js[i][j] + 1e-7)

    def test_heat_tables_name_their_method(self):
        r = self.table("bumpy", {"sources": [0, 3]})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "table_response.json")
        self.assertEqual(body["method"]["name"], "heat")
        self.assertTrue(r.headers.get("x-heatgeo-method", "").startswith("heat; laplacian="))

    def test_exact_limits(self):
        big = self.server.upload(to_off(icosphere(3))).json()["id"]  # 642 > 500 vertices
        r = self.server.request("POST", f"/v1/meshes/{big}/table",
                                json.dumps({"sources": [0], "method": "exact"}), JSON)
        self.assertEqual(r.status, 413, r)
        self.assertIn("--exact-max-vertices", r.json()["error"]["message"])
        r = self.table("flat", {"sources": [0], "method": "geodesic"})
        self.assertEqual(r.status, 400, r)
        r = self.table("flat", {"sources": [1000], "method": "exact"})
        self.assertEqual(r.status, 422, r)


if __name__ == "__main__":
    unittest.main()
