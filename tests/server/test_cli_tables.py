"""`heatgeo nearest` and `heatgeo table` on a mesh file: closest points against
a brute-force loop (on a point cloud file, its nearest points), the table's JSON against its float32 file, bad input.
Run: HEATGEO_CLI_BIN=... /usr/bin/python3 test_cli_tables.py"""

import json
import os
import pathlib
import struct
import subprocess
import tempfile
import unittest

from harness import icosphere, to_off
from test_nearest_table import brute_force

CLI = os.environ.get("HEATGEO_CLI_BIN", "")
SPHERE = icosphere(2)


def run(*args):
    return subprocess.run([CLI, *args], capture_output=True, text=True, timeout=60)


class CliTables(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="heatgeo-cli-")
        cls.mesh = pathlib.Path(cls.tmp.name) / "sphere.off"
        cls.mesh.write_bytes(to_off(SPHERE))

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_nearest(self):
        points = [[0.0, 0.0, 2.0], [0.1, -0.3, 0.2], [5.0, 1.0, -1.0]]
        points_file = pathlib.Path(self.tmp.name) / "points.txt"
        points_file.write_text("# x y z\n5 1 -1\n")
        r = run("nearest", str(self.mesh), "--point", "0,0,2", "--point", "0.1,-0.3,0.2",
                "--points-file", str(points_file))
        self.assertEqual(r.returncode, 0, r.stderr)
        got = json.loads(r.stdout)["points"]
        self.assertEqual(len(got), 3)
        for p, g in zip(points, got):
            self.assertAlmostEqual(g["distance"], brute_force(SPHERE, p), delta=1e-12)

    def test_nearest_on_a_cloud(self):
        # A file without faces is a point cloud: the nearest of its points.
        cloud = pathlib.Path(self.tmp.name) / "cloud.xyz"
        points = SPHERE[0]
        cloud.write_text("".join(f"{x!r} {y!r} {z!r}\n" for x, y, z in points))
        queries = [[0.0, 0.0, 2.0], [0.1, -0.3, 0.2], list(points[17])]
        args = [a for q in queries for a in ("--point", ",".join(repr(c) for c in q))]
        r = run("nearest", str(cloud), *args)
        self.assertEqual(r.returncode, 0, r.stderr)
        got = json.loads(r.stdout)["points"]
        self.assertEqual(len(got), 3)
        for q, g in zip(queries, got):
            d2 = [sum((p[k] - q[k]) ** 2 for k in range(3)) for p in points]
            best = min(range(len(points)), key=lambda i: (d2[i], i))
            self.assertEqual(set(g), {"vertex", "xyz", "distance"}, g)
            self.assertEqual(g["vertex"], best)
            self.assertAlmostEqual(g["distance"], d2[best] ** 0.5, delta=1e-12)

    def test_table_json_and_binary(self):
        spec = ["--source", "0", "--source", "7:0.2,0.3,0.5", "--source", "0.0,0.0,1.5",
                "--target", "3", "--target", "100", "--chunk", "2"]
        r = run("table", str(self.mesh), *spec)
        self.assertEqual(r.returncode, 0, r.stderr)
        table = json.loads(r.stdout)
        self.assertEqual((table["rows"], table["cols"]), (3, 2))
        out = pathlib.Path(self.tmp.name) / "t.bin"
        r = run("table", str(self.mesh), *spec, "--out", str(out))
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(json.loads(r.stdout)["rows"], 3)
        values = struct.unpack("<6f", out.read_bytes())
        for i in range(3):
            for j in range(2):
                expect = table["distances"][i][j]
                self.assertAlmostEqual(values[2 * i + j], expect, delta=1e-6 * (1 + expect))

    def test_table_exact(self):
        vs = ["0", "10", "50", "161"]
        spec = [a for v in vs for a in ("--source", v)]
        r = run("table", str(self.mesh), *spec, "--method", "exact")
        self.assertEqual(r.returncode, 0, r.stderr)
        d = json.loads(r.stdout)["distances"]
        for i, v in enumerate(vs):
            r = run("distance", str(self.mesh), "--source", v, "--method", "exact")
            self.assertEqual(r.returncode, 0, r.stderr)
            row = [float(x) for x in r.stdout.split()]
            self.assertEqual(d[i][i], 0.0)
            for j, w in enumerate(vs):
                self.assertAlmostEqual(d[i][j], row[int(w)], delta=1e-12 * row[int(w)])
                self.assertAlmostEqual(d[i][j], d[j][i], delta=1e-9 * d[i][j])
                # Never shorter than the chord through the sphere.
                a, b = SPHERE[0][int(v)], SPHERE[0][int(w)]
                chord = sum((a[k] - b[k]) ** 2 for k in range(3)) ** 0.5
                self.assertGreaterEqual(d[i][j] * (1 + 1e-12), chord)
        r = run("table", str(self.mesh), "--source", "0", "--method", "fast")
        self.assertNotEqual(r.returncode, 0)

    def test_bad_input(self):
        for args in (["nearest", str(self.mesh), "--point", "nan,0,0"],
                     ["nearest", str(self.mesh), "--point", "1,2"],
                     ["table", str(self.mesh), "--source", "0", "--target", "999"],
                     ["table", str(self.mesh)]):
            r = run(*args)
            self.assertEqual(r.returncode, 1, args)
            self.assertIn("heatgeo:", r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
