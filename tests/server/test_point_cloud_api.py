"""Point-cloud uploads over real HTTP: xyz and JSON {"points": ...} bodies
are prepared as clouds (report kind point_cloud, spacing, components), their
distances match great circles on a sampled sphere, separated clouds give
null, /nearest answers the nearest cloud point (against brute force), and
bad clouds get a clear 4xx. Run: HEATGEO_SERVER_BIN=... python3 test_point_cloud_api.py"""

import json
import math
import unittest

from harness import Server, validate, wait_until


def fibonacci_sphere(n, offset=(0.0, 0.0, 0.0)):
    golden = math.pi * (3.0 - math.sqrt(5.0))
    points = []
    for i in range(n):
        z = 1.0 - 2.0 * (i + 0.5) / n
        r = math.sqrt(1.0 - z * z)
        a = golden * i
        points.append((r * math.cos(a) + offset[0], r * math.sin(a) + offset[1], z + offset[2]))
    return points


def to_xyz(points):
    return "".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in points).encode()


def great_circle(p, q):
    c = sum(a * b for a, b in zip(p, q))
    return math.acos(max(-1.0, min(1.0, c)))


class PointClouds(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server().start()

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, f"exit code {rc}: {cls.server.read_log()[-1500:]}"

    def test_xyz_upload_and_distance(self):
        points = fibonacci_sphere(1500)
        up = self.server.upload(to_xyz(points))
        self.assertEqual(up.status, 201, up)
        body = up.json()
        validate(body, "upload_response.json")
        report = body["report"]
        self.assertEqual((report["format"], report["kind"]), ("xyz", "point_cloud"))
        self.assertEqual((body["vertices"], body["faces"]), (1500, 0))
        self.assertEqual(report["topology"]["components"], 1)
        spacing = report["spacing"]
        self.assertLessEqual(spacing["min"], spacing["mean"])
        self.assertLessEqual(spacing["mean"], spacing["max"])
        # n points on the unit sphere: about sqrt(4 pi / n) apart.
        self.assertLess(abs(spacing["mean"] - math.sqrt(4 * math.pi / 1500)) / spacing["mean"], 0.3)

        r = self.server.distance(body["id"], {"sources": [0]})
        self.assertEqual(r.status, 200, r)
        validate(r.json(), "distance_response.json")
        d = r.json()["distances"]
        self.assertEqual(len(d), 1500)
        self.assertEqual(d[0], 0)
        errors = [abs(d[v] - great_circle(points[0], points[v])) / great_circle(points[0], points[v])
                  for v in range(1, 1500) if great_circle(points[0], points[v]) > 0.2]
        # The core's tests hold 4000 points within 2.5%; 1500 within 4%.
        self.assertLess(sum(errors) / len(errors), 0.04)

    def test_json_points_and_separated_clouds(self):
        points = fibonacci_sphere(300) + fibonacci_sphere(300, offset=(10.0, 0.0, 0.0))
        up = self.server.upload(json.dumps({"points": points}).encode(),
                                headers={"Content-Type": "application/json"})
        self.assertEqual(up.status, 201, up)
        self.assertEqual(up.json()["report"]["kind"], "point_cloud")
        self.assertEqual(up.json()["report"]["topology"]["components"], 2)
        r = self.server.distance(up.json()["id"], {"sources": [0]})
        self.assertEqual(r.status, 200, r)
        d = r.json()["distances"]
        self.assertTrue(all(x is not None for x in d[:300]))
        self.assertTrue(all(x is None for x in d[300:]))

    def test_positions_snap_to_the_nearest_point(self):
        # A cloud has no surface: a position source is its nearest point
        # (found here by brute force), and what needs faces says so.
        points = fibonacci_sphere(800)
        up = self.server.upload(to_xyz(points))
        self.assertEqual(up.status, 201, up)
        mesh_id = up.json()["id"]
        for q in [(0.3, -0.2, 1.4), (0.0, 0.0, 0.05), (-2.0, 1.0, 0.5)]:
            nearest = min(range(len(points)), key=lambda i: sum((points[i][k] - q[k]) ** 2 for k in range(3)))
            by_point = self.server.distance(mesh_id, {"sources": [{"point": list(q)}]})
            by_index = self.server.distance(mesh_id, {"sources": [nearest]})
            self.assertEqual(by_point.status, 200, by_point)
            self.assertEqual(by_point.json()["distances"], by_index.json()["distances"])
        r = self.server.request("POST", f"/v1/meshes/{mesh_id}/path",
                                json.dumps({"source": 0, "targets": [5]}).encode(),
                                headers={"Content-Type": "application/json"})
        self.assertEqual(r.status, 400, r.body[:200])
        validate(r.json(), "error.json")
        self.assertIn("point cloud", r.json()["error"]["message"])
        r = self.server.distance(mesh_id, {"sources": [0], "method": "exact"})
        self.assertEqual(r.status, 400, r)
        self.assertIn("point cloud", r.json()["error"]["message"])

    def test_nearest_is_the_nearest_cloud_point(self):
        # Against a brute-force scan; a duplicated point ties, and the lower
        # index wins. Each answer's point also snaps a position source.
        points = fibonacci_sphere(700) + [fibonacci_sphere(700)[123]]
        up = self.server.upload(to_xyz(points))
        self.assertEqual(up.status, 201, up)
        mesh_id = up.json()["id"]
        queries = [[0.3, -0.2, 1.4], [0.0, 0.0, 0.05], [-2.0, 1.0, 0.5], list(points[123]),
                   [c * 1.02 for c in points[123]], list(points[699])]
        r = self.server.request("POST", f"/v1/meshes/{mesh_id}/nearest",
                                json.dumps({"points": queries}).encode(),
                                headers={"Content-Type": "application/json"})
        self.assertEqual(r.status, 200, r.body[:300])
        body = r.json()
        validate(body, "nearest_response.json")
        self.assertEqual(len(body["points"]), len(queries))
        for q, hit in zip(queries, body["points"]):
            d2 = [sum((p[k] - q[k]) ** 2 for k in range(3)) for p in points]
            best = min(range(len(points)), key=lambda i: (d2[i], i))
            self.assertEqual(set(hit), {"vertex", "xyz", "distance"}, hit)
            self.assertEqual(hit["vertex"], best, q)
            self.assertEqual(hit["xyz"], list(points[best]))
            self.assertAlmostEqual(hit["distance"], math.sqrt(d2[best]), delta=1e-12)
        self.assertEqual(body["points"][3]["vertex"], 123)  # not the copy at 700
        bad = self.server.request("POST", f"/v1/meshes/{mesh_id}/nearest",
                                  json.dumps({"points": [[0, 0, 0], [0, 1e31, 0]]}).encode(),
                                  headers={"Content-Type": "application/json"})
        self.assertEqual(bad.status, 400, bad.body[:200])
        validate(bad.json(), "error.json")
        self.assertIn("points[1]", bad.json()["error"]["message"])

    def test_async_upload_of_a_cloud(self):
        # The report's triangulation goes on to the background preparation:
        # the same components and distances as a synchronous upload's.
        points = fibonacci_sphere(900) + fibonacci_sphere(200, offset=(5.0, 0.0, 0.0))
        up = self.server.upload(to_xyz(points), headers={"Prefer": "respond-async"})
        self.assertEqual(up.status, 202, up)
        body = up.json()
        validate(body, "mesh.json")
        self.assertEqual(body["report"]["topology"]["components"], 2)

        def settled():
            r = self.server.request("GET", f"/v1/meshes/{body['id']}")
            return r.json() if r.json()["state"] != "preparing" else None
        record = wait_until(settled, "the cloud's background preparation", timeout=60)
        self.assertEqual(record["state"], "ready", record)
        d = self.server.distance(body["id"], {"sources": [0]}).json()["distances"]
        self.assertTrue(all(x is None for x in d[900:]))
        errors = [abs(d[v] - great_circle(points[0], points[v])) / great_circle(points[0], points[v])
                  for v in range(1, 900) if great_circle(points[0], points[v]) > 0.2]
        # 1500 points within 4% (test_xyz_upload_and_distance); 900 within 5%.
        self.assertLess(sum(errors) / len(errors), 0.05)

    def test_bad_clouds(self):
        cases = [
            (b"0 0 0\n1 0 0\n0 1 nan\n", 422, "invalid_mesh"),
            (b"0 0 0\n1 0 0\n", 422, "invalid_mesh"),
            (b"0 0 0\n1 0 zero\n0 1 0\n", 400, "invalid_input"),
            (b"99999999999\n0 0 0\n", 413, "too_large"),
            (to_xyz([(float(i), 0.0, 0.0) for i in range(20)]), 422, "invalid_mesh"),
        ]
        for payload, status, code in cases:
            r = self.server.upload(payload, "?format=xyz")
            self.assertEqual(r.status, status, (payload[:40], r.body[:200]))
            body = r.json()
            validate(body, "error.json")
            self.assertEqual(body["error"]["code"], code, body)


if __name__ == "__main__":
    unittest.main()
