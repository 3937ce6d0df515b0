"""End-to-end tests of POST /v1/meshes/{id}/path over real HTTP: straight
lines on a flat grid (exact), great circles on a sphere (to the polyhedral
tolerance), null for another component, the response against
proto/schemas/path_response.json, and the errors.
Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_path.py"""

import json
import math
import unittest

from harness import Server, concatenate, grid, icosphere, to_off, validate

GRID = grid(12, 6, width=2.0, height=1.0)
SPHERE = icosphere(3)
TWO_PARTS = concatenate(grid(4, 4), grid(3, 3, offset=(5.0, 0.0, 0.0)))  # 25 + 16 vertices


def position(mesh, face, bary):
    verts, faces = mesh
    s = sum(bary)
    return [sum(bary[k] / s * verts[faces[face][k]][c] for k in range(3)) for c in range(3)]


def check_path(test, mesh, path):
    """xyz matches face and bary; each point lies on the face of the next; length is the sum."""
    verts, faces = mesh
    pts = path["points"]
    length = 0.0
    for k, p in enumerate(pts):
        for a, b in zip(position(mesh, p["face"], p["bary"]), p["xyz"]):
            test.assertAlmostEqual(a, b, places=9)
        if k > 0:
            prev = pts[k - 1]
            support = {faces[prev["face"]][i] for i in range(3) if prev["bary"][i] > 1e-12}
            test.assertTrue(support <= set(faces[p["face"]]),
                            f"points {k - 1} and {k} share no face")
            length += math.dist(prev["xyz"], p["xyz"])
    test.assertAlmostEqual(path["length"], length, places=9)


class PathEndpoint(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server("--max-path-targets", "8").start()
        cls.ids = {}
        for name, mesh in (("grid", GRID), ("sphere", SPHERE), ("two", TWO_PARTS)):
            r = cls.server.upload(to_off(mesh))
            assert r.status in (200, 201), r
            cls.ids[name] = r.json()["id"]

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def post(self, name, payload, headers=None):
        h = {"Content-Type": "application/json"}
        h.update(headers or {})
        mid = self.ids.get(name, name)
        return self.server.request("POST", f"/v1/meshes/{mid}/path", json.dumps(payload), h)

    def test_straight_on_a_grid(self):
        verts = GRID[0]
        targets = [90, 12, 45, {"face": 100, "bary": [0.2, 0.3, 0.5]}, 0]
        r = self.post("grid", {"source": 0, "targets": targets})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "path_response.json")
        self.assertEqual(body["count"], len(targets))
        for t, path in zip(targets, body["paths"]):
            end = verts[t] if isinstance(t, int) else position(GRID, t["face"], t["bary"])
            check_path(self, GRID, path)
            self.assertAlmostEqual(path["length"], math.dist(verts[0], end), places=9)
            for a, b in zip(path["points"][-1]["xyz"], end):
                self.assertAlmostEqual(a, b, places=9)
        self.assertEqual(len(body["paths"][-1]["points"]), 1)  # source == target
        self.assertEqual(body["paths"][-1]["length"], 0)

    def test_great_circles_on_a_sphere(self):
        verts = SPHERE[0]
        targets = list(range(20, len(verts), 80))
        r = self.post("sphere", {"source": 1, "targets": targets})
        self.assertEqual(r.status, 200, r)
        validate(r.json(), "path_response.json")
        for t, path in zip(targets, r.json()["paths"]):
            check_path(self, SPHERE, path)
            chord = math.dist(verts[1], verts[t])
            arc = 2 * math.asin(min(1.0, chord / 2))
            self.assertGreaterEqual(path["length"], chord - 1e-12)
            self.assertLess(abs(path["length"] - arc) / max(arc, 1e-9), 0.02)

    def test_exact_method_paths_match_exact_distances(self):
        # Traced on exact distances, a path is a surface curve: never shorter
        # than the exact distance (from the exact method on /distance), and
        # on this convex polyhedron straightened to it.
        verts = SPHERE[0]
        targets = list(range(20, len(verts), 80))
        r = self.post("sphere", {"source": 1, "targets": targets, "method": "exact"})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "path_response.json")
        self.assertEqual(body["method"], {"name": "exact", "chosen_by": "request"})
        d = self.server.distance(self.ids["sphere"], {"sources": [1], "method": "exact"}).json()
        for t, path in zip(targets, body["paths"]):
            check_path(self, SPHERE, path)
            exact = d["distances"][t]
            self.assertGreaterEqual(path["length"], exact * (1 - 1e-9))
            self.assertLessEqual(path["length"], exact * 1.005)
        heat = self.post("sphere", {"source": 1, "targets": targets[:1]}).json()
        self.assertEqual(heat["method"]["name"], "heat")

    def test_other_component_is_null(self):
        r = self.post("two", {"source": 0, "targets": [30, 24, {"face": 40, "bary": [1, 1, 1]}]})
        self.assertEqual(r.status, 200, r)
        body = r.json()
        validate(body, "path_response.json")
        self.assertIsNone(body["paths"][0])
        self.assertIsNotNone(body["paths"][1])
        self.assertIsNone(body["paths"][2])

    def test_errors(self):
        def expect(r, status, code):
            self.assertEqual(r.status, status, r)
            body = r.json()
            validate(body, "error.json")
            self.assertEqual(body["error"]["code"], code, body)
            return body["error"]["message"]

        self.assertIn("targets", expect(self.post("grid", {"source": 0, "targets": []}), 400,
                                        "invalid_input"))
        expect(self.post("grid", {"targets": [1]}), 400, "invalid_input")
        expect(self.post("grid", {"source": 0}), 400, "invalid_input")
        expect(self.post("grid", {"source": 0, "targets": [1], "extra": 1}), 400, "invalid_input")
        expect(self.post("grid", {"source": [0], "targets": [1]}), 400, "invalid_input")
        expect(self.post("grid", {"source": 0, "targets": [{"face": 0, "bary": [1, -1, 0]}]}), 400,
               "invalid_input")
        self.assertIn("targets[1]", expect(self.post("grid", {"source": 0, "targets": [1, 9999]}),
                                           422, "out_of_range"))
        expect(self.post("grid", {"source": {"face": 9999, "bary": [1, 0, 0]}, "targets": [1]}), 422,
               "out_of_range")
        self.assertIn("--max-path-targets",
                      expect(self.post("grid", {"source": 0, "targets": list(range(9))}), 413,
                             "too_large"))
        expect(self.post("grid", {"source": 0, "targets": [1]}, {"Content-Type": "application/xml"}),
               415, "unsupported_format")
        expect(self.post("f" * 64, {"source": 0, "targets": [1]}), 404, "not_found")
        r = self.server.request("POST", f"/v1/meshes/{self.ids['grid']}/path", "{not json",
                                {"Content-Type": "application/json"})
        expect(r, 400, "invalid_input")


if __name__ == "__main__":
    unittest.main()
