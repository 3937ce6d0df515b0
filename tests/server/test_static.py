"""The web viewer's static files and the geometry endpoint, over
real HTTP: Content-Type by extension, cache validators, no way out of the
web root (raw request lines, so nothing normalizes the path first), API routes
still first, and GET /v1/meshes/{id}/geometry against the uploaded file.
Run: HEATGEO_SERVER_BIN=... /usr/bin/python3 test_static.py"""

import os
import pathlib
import socket
import struct
import tempfile
import unittest

from harness import Server, icosphere, openapi, to_off, validate

SECRET = b"secret-outside-the-web-root"


def raw_get(server, target):
    """Sends `GET target` byte for byte; returns (status, body)."""
    with socket.create_connection(("127.0.0.1", server.port), timeout=10) as s:
        s.sendall(b"GET " + target + b" HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n")
        data = b""
        while chunk := s.recv(65536):
            data += chunk
    head, _, body = data.partition(b"\r\n\r\n")
    return int(head.split(b" ")[1]), body


def parse_geometry(body):
    magic, version, ptype, itype, nv, nf = struct.unpack_from("<4s5I", body)
    return magic, version, ptype, itype, nv, nf


class StaticFiles(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="heatgeo-web-")
        base = pathlib.Path(cls.tmp.name)
        (base / "secret.txt").write_bytes(SECRET)
        (base / "outside").mkdir()
        (base / "outside" / "secret.txt").write_bytes(SECRET)
        root = base / "web"
        (root / "sub").mkdir(parents=True)
        (root / "index.html").write_text("<!doctype html><title>viewer</title>")
        (root / "main.js").write_text("export const x = 1;\n")
        (root / "style.css").write_text("body { margin: 0 }\n")
        (root / "pic.png").write_bytes(b"\x89PNG\r\n\x1a\n")
        (root / "data.xyz").write_bytes(b"\x00\x01")
        (root / "sub" / "index.html").write_text("<p>sub</p>")
        os.symlink(base / "outside", root / "link")
        os.symlink(base / "secret.txt", root / "secret-link.txt")
        cls.server = Server("--web-root", str(root)).start()

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()
        cls.tmp.cleanup()

    def test_content_types_and_cache_headers(self):
        for path, ctype in [("/", "text/html; charset=utf-8"), ("/index.html", "text/html; charset=utf-8"),
                            ("/main.js", "text/javascript; charset=utf-8"),
                            ("/style.css", "text/css; charset=utf-8"), ("/pic.png", "image/png"),
                            ("/data.xyz", "application/octet-stream"),
                            ("/sub/", "text/html; charset=utf-8"), ("/sub", "text/html; charset=utf-8")]:
            r = self.server.request("GET", path)
            self.assertEqual(r.status, 200, path)
            self.assertEqual(r.headers["content-type"], ctype, path)
            self.assertEqual(r.headers["cache-control"], "no-cache", path)
            self.assertEqual(r.headers["x-content-type-options"], "nosniff", path)
            self.assertRegex(r.headers["etag"], r'^"[0-9a-f]+-[0-9a-f]+"$', path)
        self.assertEqual(self.server.request("GET", "/sub/").body, b"<p>sub</p>")
        self.assertEqual(self.server.request("GET", "/main.js").body, b"export const x = 1;\n")

    def test_etag_revalidation_and_head(self):
        r = self.server.request("GET", "/main.js")
        etag = r.headers["etag"]
        again = self.server.request("GET", "/main.js", headers={"If-None-Match": etag})
        self.assertEqual(again.status, 304)
        self.assertEqual(again.body, b"")
        other = self.server.request("GET", "/main.js", headers={"If-None-Match": '"0-0"'})
        self.assertEqual(other.status, 200)
        head = self.server.request("HEAD", "/main.js")
        self.assertEqual(head.status, 200)
        self.assertEqual(head.body, b"")
        self.assertEqual(head.headers["etag"], etag)

    def test_no_way_out_of_the_root(self):
        targets = [b"/../secret.txt", b"/../../../../etc/passwd", b"/sub/../../secret.txt",
                   b"/%2e%2e/secret.txt", b"/%2E%2E/%2e%2e/etc/passwd", b"/..%2fsecret.txt",
                   b"/sub%2f..%2f..%2fsecret.txt", b"/sub/..%5c..%5csecret.txt",
                   b"/..\\secret.txt", b"//etc/passwd", b"/./index.html", b"/sub/./index.html",
                   b"/index.html%00.png", b"/link/secret.txt", b"/secret-link.txt",
                   b"/sub/../index.html"]
        for target in targets:
            status, body = raw_get(self.server, target)
            self.assertIn(status, (400, 404), target)
            self.assertNotIn(SECRET, body, target)
            self.assertNotIn(b"root:", body, target)
        # The server is still fine afterwards.
        self.assertEqual(self.server.request("GET", "/").status, 200)

    def test_missing_files_and_methods(self):
        r = self.server.request("GET", "/nope.js")
        self.assertEqual(r.status, 404)
        validate(r.json(), "error.json")
        self.assertEqual(self.server.request("POST", "/index.html", b"x").status, 404)

    def test_api_routes_come_first(self):
        r = self.server.request("GET", "/v1/meshes")
        self.assertEqual(r.status, 200)
        validate(r.json(), "mesh_list.json")
        r = self.server.request("GET", "/v1/no-such-thing")
        self.assertEqual(r.status, 404)
        self.assertEqual(r.json()["error"]["code"], "not_found")

    def test_documented(self):
        paths = openapi()["paths"]
        self.assertIn("/", paths)
        self.assertIn("/v1/meshes/{id}/geometry", paths)


class NoViewer(unittest.TestCase):
    def test_root_says_the_viewer_is_missing(self):
        with tempfile.TemporaryDirectory() as empty:
            with Server("--web-root", os.path.join(empty, "missing")) as server:
                r = server.request("GET", "/")
                self.assertEqual(r.status, 404)
                body = r.json()
                validate(body, "error.json")
                self.assertIn("web viewer is not installed", body["error"]["message"])
                self.assertIn("web_root", server.read_log())


class Geometry(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = Server().start()

    @classmethod
    def tearDownClass(cls):
        cls.server.stop()

    def test_triangles_match_the_server_face_order(self):
        # A quad and a pentagon (fan-triangulated by the reader from their
        # first corner), then a triangle; coordinates exact in float32.
        off = (b"OFF\n7 3 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 0 0.5\n2 1 0.25\n-1 0.5 0\n"
               b"4 0 1 2 3\n5 1 4 5 2 3\n3 0 3 6\n")
        up = self.server.upload(off)
        self.assertEqual(up.status, 201, up)
        mesh_id = up.json()["id"]
        self.assertEqual(up.json()["faces"], 6)
        r = self.server.request("GET", f"/v1/meshes/{mesh_id}/geometry")
        self.assertEqual(r.status, 200)
        self.assertEqual(r.headers["content-type"], "application/octet-stream")
        self.assertIn("immutable", r.headers["cache-control"])
        body = r.body
        magic, version, ptype, itype, nv, nf = parse_geometry(body)
        self.assertEqual((magic, version, ptype, itype, nv, nf), (b"HGEO", 1, 1, 1, 7, 6))
        self.assertEqual(len(body), 24 + 12 * nv + 12 * nf)
        positions = struct.unpack_from(f"<{3 * nv}f", body, 24)
        self.assertEqual(positions, (0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 2, 0, 0.5, 2, 1, 0.25, -1, 0.5, 0))
        faces = struct.unpack_from(f"<{3 * nf}I", body, 24 + 12 * nv)
        expected = [(0, 1, 2), (0, 2, 3), (1, 4, 5), (1, 5, 2), (1, 2, 3), (0, 3, 6)]
        self.assertEqual([faces[i:i + 3] for i in range(0, len(faces), 3)], expected)
        # The body is an upload in its own right, of the same mesh: same ID.
        again = self.server.upload(body, "?format=raw")
        self.assertEqual(again.status, 200, again)
        self.assertEqual(again.json()["id"], mesh_id)
        # A surface point on face 4 (the pentagon's last fan triangle) is
        # where the geometry says it is: at its corner 3, distance 0 from vertex 3.
        d = self.server.distance(mesh_id, {"sources": [3], "targets": [{"face": 4, "bary": [0, 0, 1]}]})
        self.assertEqual(d.json()["distances"], [0])

    def test_icosphere_round_trip(self):
        verts, faces = icosphere(3)
        up = self.server.upload(to_off((verts, faces))).json()
        body = self.server.request("GET", f"/v1/meshes/{up['id']}/geometry").body
        _, _, _, _, nv, nf = parse_geometry(body)
        self.assertEqual((nv, nf), (len(verts), len(faces)))
        got = struct.unpack_from(f"<{3 * nv}f", body, 24)
        for i, v in enumerate(verts):
            for k in range(3):
                self.assertAlmostEqual(got[3 * i + k], v[k], delta=1e-7)
        self.assertEqual(list(struct.unpack_from(f"<{3 * nf}I", body, 24 + 12 * nv)),
                         [i for f in faces for i in f])

    def test_unknown_mesh(self):
        r = self.server.request("GET", "/v1/meshes/" + "0" * 64 + "/geometry")
        self.assertEqual(r.status, 404)
        validate(r.json(), "error.json")
        self.assertEqual(self.server.request("GET", "/v1/meshes/xyz/geometry").status, 404)
        self.assertEqual(self.server.request("DELETE", "/v1/meshes/" + "0" * 64 + "/geometry").status, 405)


if __name__ == "__main__":
    unittest.main(verbosity=2)
