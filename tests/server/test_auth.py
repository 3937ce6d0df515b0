"""Clients sharing one server: API keys and roles, per-client
namespaces (the whole isolation matrix), quotas, rate and concurrency limits,
key reload on SIGHUP, HTTPS, and `heatgeo keygen`. Keys are made here with
Python's own CSPRNG and hashlib; expected IDs are computed here from the
canonical mesh form, independently of the server.
Run: HEATGEO_SERVER_BIN=... HEATGEO_CLI_BIN=... /usr/bin/python3 test_auth.py"""

import hashlib
import json
import os
import pathlib
import re
import secrets
import signal
import ssl
import struct
import subprocess
import tempfile
import threading
import unittest
from concurrent.futures import ThreadPoolExecutor

from harness import Server, grid, icosphere, to_obj, to_off, validate, wait_until

CLI_BIN = os.environ.get("HEATGEO_CLI_BIN", "")
SPHERE = icosphere(2)  # 162 vertices
SHARED = grid(6, 5)    # uploaded by both clients
ONLY_ALICE = grid(4, 4, offset=(0.0, 0.0, 1.0))


def new_key():
    return "hg_" + secrets.token_urlsafe(32)


def entry(name, key, role):
    return {"name": name, "key_sha256": hashlib.sha256(key.encode()).hexdigest(), "role": role}


def bearer(key):
    return {"Authorization": f"Bearer {key}"}


def content_id(mesh, time_factor="1", boundary="average", laplacian="auto"):
    """The server's content ID, from docs/deployment.md: SHA-256 of the
    canonical binary form followed by the options."""
    verts, faces = mesh
    out = b"HGMESH01" + struct.pack("<QQ", len(verts), len(faces))
    for v in verts:
        out += struct.pack("<3d", *[0.0 if x == 0 else float(x) for x in v])
    for f in faces:
        out += struct.pack("<3I", *f)
    out += f"\noptions:time_factor={time_factor};boundary={boundary};laplacian={laplacian}".encode()
    return hashlib.sha256(out).hexdigest()


def api_id(owner, cid):
    return hashlib.sha256(f"heatgeo-owner\n{owner}\n{cid}".encode()).hexdigest()


def expect_error(test, r, status, code):
    test.assertEqual(r.status, status, r)
    body = r.json()
    validate(body, "error.json")
    test.assertEqual(body["error"]["code"], code, body)
    return body


_KEY_DIR = tempfile.TemporaryDirectory(prefix="heatgeo-keys-")  # removed at exit


class KeyFile:
    count = 0

    def __init__(self, doc):
        KeyFile.count += 1
        self.path = pathlib.Path(_KEY_DIR.name) / f"keys-{KeyFile.count}.json"
        self.write(doc)

    def write(self, doc):
        tmp = self.path.with_suffix(".tmp")
        tmp.write_text(json.dumps(doc) if not isinstance(doc, str) else doc)
        os.replace(tmp, self.path)


class Isolation(unittest.TestCase):
    """Two clients, every endpoint, own versus foreign versus unknown IDs."""

    @classmethod
    def setUpClass(cls):
        cls.keys = {n: new_key() for n in ("alice_w", "alice_r", "bob_w", "bob_r", "ops")}
        cls.keyfile = KeyFile({
            "clients": [entry("alice", cls.keys["alice_w"], "write"),
                        entry("alice", cls.keys["alice_r"], "read"),
                        entry("bob", cls.keys["bob_w"], "write"),
                        entry("bob", cls.keys["bob_r"], "read"),
                        entry("ops", cls.keys["ops"], "admin")],
            "defaults": {"requests_per_second": 0}})
        cls.server = Server("--api-keys", str(cls.keyfile.path)).start()

    @classmethod
    def tearDownClass(cls):
        rc = cls.server.stop()
        assert rc == 0, cls.server.read_log()

    def req(self, who, method, path, body=None, headers=None):
        h = dict(bearer(self.keys[who])) if who else {}
        h.update(headers or {})
        return self.server.request(method, path, body, h)

    def upload(self, who, mesh):
        return self.req(who, "POST", "/v1/meshes", to_off(mesh))

    def test_missing_wrong_and_malformed_keys(self):
        mid = "0" * 64
        routes = [("GET", "/v1/meshes", None), ("POST", "/v1/meshes", to_off(SPHERE)),
                  ("GET", f"/v1/meshes/{mid}", None), ("DELETE", f"/v1/meshes/{mid}", None),
                  ("POST", f"/v1/meshes/{mid}/distance", b'{"sources": [0]}'),
                  ("GET", "/v1/meshes/not-an-id", None)]
        wrong = new_key()
        for method, path, body in routes:
            r = self.server.request(method, path, body)
            expect_error(self, r, 401, "unauthorized")
            self.assertEqual(r.headers.get("www-authenticate"), 'Bearer realm="heatgeo"')
            for header in (f"Bearer {wrong}", "Bearer", f"Basic {self.keys['ops']}",
                           f"Bearer {self.keys['ops']}x", self.keys["ops"]):
                r = self.server.request(method, path, body, {"Authorization": header})
                expect_error(self, r, 401, "unauthorized")
                self.assertTrue(r.headers.get("www-authenticate", "").startswith("Bearer "), r)
        # The scheme is case-insensitive (RFC 7235).
        r = self.server.request("GET", "/v1/meshes", None,
                                {"Authorization": f"bearer {self.keys['alice_r']}"})
        self.assertEqual(r.status, 200, r)
        # Operations endpoints stay open: probes and scrapers carry no keys.
        for path in ("/healthz", "/readyz", "/metrics", "/v1/openapi.yaml"):
            self.assertEqual(self.server.request("GET", path).status, 200, path)
        # CORS preflights never carry credentials, and must allow the header.
        r = self.server.request("OPTIONS", "/v1/meshes")
        self.assertEqual(r.status, 204)

    def test_refusals_do_not_read_the_body(self):
        import socket
        # 100 MB declared, 64 KiB sent: the 401 comes without the rest.
        with socket.create_connection(("127.0.0.1", self.server.port), timeout=10) as sock:
            sock.sendall(b"POST /v1/meshes HTTP/1.1\r\nHost: x\r\nContent-Length: 100000000\r\n\r\n")
            sock.sendall(b"0" * 65536)
            head = b""  # up to the end of the head, however the reads split it
            while b"\r\n\r\n" not in head and (chunk := sock.recv(4096)):
                head += chunk
            self.assertTrue(head.startswith(b"HTTP/1.1 401"), head[:200])
            self.assertIn(b"Connection: close", head)
        # A small refused body is drained: the connection stays usable.
        conn = self.server.connection()
        r1 = self.server.request("POST", "/v1/meshes", to_off(SPHERE), bearer(self.keys["alice_r"]),
                                 conn=conn)
        expect_error(self, r1, 403, "forbidden")
        r2 = self.server.request("GET", "/v1/meshes", None, bearer(self.keys["alice_r"]), conn=conn)
        self.assertEqual(r2.status, 200)
        conn.close()

    def test_roles(self):
        r = self.upload("alice_r", SPHERE)
        body = expect_error(self, r, 403, "forbidden")
        self.assertIn("'read'", body["error"]["message"])
        r = self.upload("alice_w", SPHERE)
        self.assertIn(r.status, (200, 201), r)
        mid = r.json()["id"]
        self.assertEqual(mid, api_id("alice", content_id(SPHERE)))
        # read: query, get, list its client's meshes; not delete.
        self.assertEqual(self.req("alice_r", "GET", f"/v1/meshes/{mid}").status, 200)
        r = self.req("alice_r", "POST", f"/v1/meshes/{mid}/distance", b'{"sources": [0]}')
        self.assertEqual(r.status, 200, r)
        self.assertIn(mid, [m["id"] for m in self.req("alice_r", "GET", "/v1/meshes").json()["meshes"]])
        expect_error(self, self.req("alice_r", "DELETE", f"/v1/meshes/{mid}"), 403, "forbidden")
        # Only admin lists every client's meshes.
        for who in ("alice_r", "alice_w", "bob_w"):
            expect_error(self, self.req(who, "GET", "/v1/meshes?all=true"), 403, "forbidden")
        r = self.req("ops", "GET", "/v1/meshes?all=true")
        self.assertEqual(r.status, 200)
        validate(r.json(), "mesh_list.json")
        owners = {m["id"]: m["owner"] for m in r.json()["meshes"]}
        self.assertEqual(owners.get(mid), "alice")
        expect_error(self, self.req("ops", "GET", "/v1/meshes?all=maybe"), 400, "invalid_input")
        # An admin key is a client too: it may upload and query its own meshes.
        r = self.upload("ops", ONLY_ALICE)
        self.assertEqual(r.status, 201, r)
        self.assertEqual(self.req("ops", "DELETE", f"/v1/meshes/{r.json()['id']}").status, 204)

    def test_isolation_matrix(self):
        cid_shared = content_id(SHARED)
        a = self.upload("alice_w", SHARED)
        b = self.upload("bob_w", SHARED)
        self.assertEqual((a.status, b.status), (201, 201), (a, b))
        validate(a.json(), "upload_response.json")
        a_id, b_id = a.json()["id"], b.json()["id"]
        # Two meshes from the API's point of view; IDs include the owner.
        self.assertEqual(a_id, api_id("alice", cid_shared))
        self.assertEqual(b_id, api_id("bob", cid_shared))
        self.assertNotEqual(a_id, b_id)
        self.assertTrue(a.json()["created"] and b.json()["created"])
        # ... sharing one stored blob underneath.
        blob = self.server.data_dir / "meshes" / f"{cid_shared}.mesh"
        self.assertTrue(blob.is_file())
        # The same file again by its owner is the same mesh.
        again = self.req("alice_w", "POST", "/v1/meshes", to_obj(SHARED))
        self.assertEqual((again.status, again.json()["id"], again.json()["created"]),
                         (200, a_id, False))
        own_only = self.upload("alice_w", ONLY_ALICE).json()["id"]

        unknown = secrets.token_hex(32)
        query = b'{"sources": [0]}'
        probes = [
            ("GET", "/v1/meshes/{}", None, {}),
            ("HEAD", "/v1/meshes/{}", None, {}),
            ("GET", "/v1/meshes/{}/geometry", None, {}),
            ("POST", "/v1/meshes/{}/distance", query, {"Content-Type": "application/json"}),
            ("POST", "/v1/meshes/{}/distance", query, {"Accept": "application/octet-stream"}),
            # Bodies that would be 400, 413 or 422 on an own mesh: ownership is
            # checked first, so a foreign ID still answers exactly 404.
            ("POST", "/v1/meshes/{}/distance", b"{not json", {}),
            ("POST", "/v1/meshes/{}/distance", b'{"sources": [100000]}', {}),
            ("POST", "/v1/meshes/{}/distance", b'{"sources": [0], "targets": [99999]}', {}),
            ("POST", "/v1/meshes/{}/distance", json.dumps({"source_sets": [[0]] * 500}).encode(), {}),
            ("DELETE", "/v1/meshes/{}", None, {}),
        ]
        ignored = {"x-request-id", "date"}
        for who in ("bob_r", "bob_w"):
            for method, template, body, headers in probes:
                for foreign in (a_id, own_only):
                    rf = self.req(who, method, template.format(foreign), body, headers)
                    ru = self.req(who, method, template.format(unknown), body, headers)
                    with self.subTest(who=who, method=method, path=template, body=body):
                        if method == "DELETE" and who == "bob_r":
                            expect_error(self, rf, 403, "forbidden")
                            self.assertEqual(rf.body, ru.body)
                            continue
                        self.assertEqual((rf.status, ru.status), (404, 404))
                        if method != "HEAD":
                            expect_error(self, rf, 404, "not_found")
                        # Byte for byte what an ID that never existed gets.
                        self.assertEqual(rf.body, ru.body.replace(unknown.encode(), foreign.encode()))
                        hf = {k: v for k, v in rf.headers.items() if k not in ignored}
                        hu = {k: v for k, v in ru.headers.items() if k not in ignored}
                        self.assertEqual(hf, hu)
        # Alice's meshes survived Bob's attempts, including his DELETEs.
        for mid in (a_id, own_only):
            self.assertEqual(self.req("alice_r", "GET", f"/v1/meshes/{mid}").status, 200)

        # The same bytes, the same distances for both owners.
        da = self.req("alice_r", "POST", f"/v1/meshes/{a_id}/distance", query).json()
        db = self.req("bob_r", "POST", f"/v1/meshes/{b_id}/distance", query).json()
        validate(da, "distance_response.json")
        self.assertEqual(da["id"], a_id)
        self.assertEqual(db["id"], b_id)
        self.assertEqual(da["distances"], db["distances"])

        # Listing shows only the caller's meshes.
        la = {m["id"] for m in self.req("alice_r", "GET", "/v1/meshes").json()["meshes"]}
        lb = {m["id"] for m in self.req("bob_r", "GET", "/v1/meshes").json()["meshes"]}
        self.assertIn(a_id, la)
        self.assertIn(own_only, la)
        self.assertEqual(la & lb, set())
        self.assertEqual(lb, {b_id})

        # One client's DELETE never affects the other's mesh...
        self.assertEqual(self.req("alice_w", "DELETE", f"/v1/meshes/{a_id}").status, 204)
        expect_error(self, self.req("alice_r", "GET", f"/v1/meshes/{a_id}"), 404, "not_found")
        expect_error(self, self.req("alice_w", "DELETE", f"/v1/meshes/{a_id}"), 404, "not_found")
        self.assertEqual(self.req("bob_r", "GET", f"/v1/meshes/{b_id}").status, 200)
        self.assertEqual(self.req("bob_r", "POST", f"/v1/meshes/{b_id}/distance", query).json()
                         ["distances"], db["distances"])
        self.assertTrue(blob.is_file(), "the blob went while Bob still holds it")
        # ... and the blob goes with the last reference.
        self.assertEqual(self.req("bob_w", "DELETE", f"/v1/meshes/{b_id}").status, 204)
        self.assertFalse(blob.exists())
        self.assertFalse((self.server.data_dir / "meshes" / f"{cid_shared}.json").exists())
        self.assertEqual(self.req("alice_w", "DELETE", f"/v1/meshes/{own_only}").status, 204)


class Contract(unittest.TestCase):
    def test_openapi_documents_the_scheme_and_the_new_errors(self):
        from harness import openapi
        doc = openapi()
        self.assertEqual(doc["components"]["securitySchemes"]["apiKey"],
                         {**doc["components"]["securitySchemes"]["apiKey"],
                          "type": "http", "scheme": "bearer"})
        self.assertIn({"apiKey": []}, doc["security"])
        for path, ops in doc["paths"].items():
            for method, op in ops.items():
                if method == "parameters":
                    continue
                if path.startswith("/v1/meshes"):
                    self.assertIn("401", op["responses"], (path, method))
                    self.assertIn("429", op["responses"], (path, method))
                    if method == "delete" or path == "/v1/meshes":
                        self.assertIn("403", op["responses"], (path, method))
                else:
                    self.assertEqual(op.get("security"), [], (path, method))
        for name in ("Unauthorized", "Forbidden", "TooManyRequests"):
            self.assertIn(name, doc["components"]["responses"])
        self.assertIn("WWW-Authenticate", doc["components"]["responses"]["Unauthorized"]["headers"])
        self.assertIn("Retry-After", doc["components"]["responses"]["TooManyRequests"]["headers"])


class OwnershipAcrossRestart(unittest.TestCase):
    def test_references_survive_restart_and_auth_off_ids_stay(self):
        keys = {"alice": new_key(), "bob": new_key()}
        kf = KeyFile({"clients": [entry(n, k, "write") for n, k in keys.items()]})
        with tempfile.TemporaryDirectory() as data:
            # Auth off: the ID is the content ID, as before namespaces.
            with Server(data_dir=data) as s:
                r = s.upload(to_off(SPHERE))
                self.assertEqual((r.status, r.json()["id"]), (201, content_id(SPHERE)))
            with Server("--api-keys", str(kf.path), data_dir=data) as s:
                a = s.request("POST", "/v1/meshes", to_off(SPHERE), bearer(keys["alice"]))
                self.assertEqual(a.status, 201)
                self.assertEqual(a.json()["prepare_ms"], 0)  # the blob and solver were there
                # The local user's mesh is nobody's here.
                r = s.request("GET", f"/v1/meshes/{content_id(SPHERE)}", None, bearer(keys["alice"]))
                expect_error(self, r, 404, "not_found")
            s = Server("--api-keys", str(kf.path), data_dir=data).start()
            try:
                a_id = api_id("alice", content_id(SPHERE))
                self.assertEqual(s.request("GET", f"/v1/meshes/{a_id}", None,
                                           bearer(keys["alice"])).status, 200)
                expect_error(self, s.request("GET", f"/v1/meshes/{a_id}", None, bearer(keys["bob"])),
                             404, "not_found")
                self.assertEqual(s.request("DELETE", f"/v1/meshes/{a_id}", None,
                                           bearer(keys["alice"])).status, 204)
            finally:
                s.stop()
            # The local user's reference kept the blob.
            with Server(data_dir=data) as s:
                self.assertEqual(s.request("GET", f"/v1/meshes/{content_id(SPHERE)}").status, 200)


class KeyReload(unittest.TestCase):
    def test_sighup_swaps_keys_without_dropping_requests(self):
        old_read, writer, carol = new_key(), new_key(), new_key()
        unlimited = {"requests_per_second": 0, "max_inflight_queries": 0}
        kf = KeyFile({"clients": [entry("alice", writer, "write"), entry("alice", old_read, "read")],
                      "defaults": unlimited})
        with Server("--api-keys", str(kf.path)) as s:
            mid = s.request("POST", "/v1/meshes", to_off(SPHERE), bearer(writer)).json()["id"]
            expect_error(self, s.request("GET", "/v1/meshes", None, bearer(carol)), 401,
                         "unauthorized")
            stop = threading.Event()
            statuses = []

            def hammer():
                conn = s.connection()
                while not stop.is_set():
                    r = s.request("POST", f"/v1/meshes/{mid}/distance", b'{"sources": [1]}',
                                  bearer(writer), conn=conn)
                    statuses.append(r.status)
                conn.close()

            threads = [threading.Thread(target=hammer) for _ in range(3)]
            for t in threads:
                t.start()
            try:
                wait_until(lambda: len(statuses) >= 5, "the first answers to the hammering")
                # Drop the read key, add carol's client; then a broken file.
                kf.write({"clients": [entry("alice", writer, "write"), entry("carol", carol, "read")],
                          "defaults": unlimited})
                s.proc.send_signal(signal.SIGHUP)
                wait_until(lambda: s.request("GET", "/v1/meshes", None, bearer(carol)).status == 200,
                           "carol's key to become valid", timeout=10)
                expect_error(self, s.request("GET", "/v1/meshes", None, bearer(old_read)), 401,
                             "unauthorized")
                kf.write('{"clients": [{"name": "x", "key_sha256": "nothex"}]}')
                s.proc.send_signal(signal.SIGHUP)
                s.wait_log("key file not reloaded", timeout=10)
                self.assertEqual(s.request("GET", "/v1/meshes", None, bearer(carol)).status, 200)
                # The hammering goes on after the refused reload.
                answered = len(statuses)
                wait_until(lambda: len(statuses) >= answered + 5,
                           "answers after the refused reload")
            finally:
                stop.set()
                for t in threads:
                    t.join()
            self.assertGreater(len(statuses), 10)
            self.assertEqual(set(statuses), {200}, "a request failed across the reload")
            self.assertEqual(s.proc.poll(), None)  # SIGHUP did not stop the server


class BadKeyFiles(unittest.TestCase):
    def test_server_refuses_to_start_on_a_bad_key_file(self):
        good = entry("a", new_key(), "read")
        cases = {
            "not json": "{",
            "bad role": {"clients": [dict(good, role="root")]},
            "bad hash": {"clients": [dict(good, key_sha256="ab" * 31)]},
            "bad name": {"clients": [dict(good, name="_local")]},
            "unknown field": {"clients": [dict(good, key="plaintext")]},
            "unknown limit": {"clients": [good], "limits": {"a": {"max_mesh": 1}}},
            "limits for nobody": {"clients": [good], "limits": {"b": {"max_meshes": 1}}},
            "duplicate key": {"clients": [good, dict(good, name="b")]},
        }
        for what, doc in cases.items():
            kf = KeyFile(doc)
            with self.subTest(what), tempfile.TemporaryDirectory() as data:
                s = Server("--api-keys", str(kf.path), data_dir=data)
                with self.assertRaises(RuntimeError) as ctx:
                    s.start(timeout=10)
                self.assertIn("startup failed", str(ctx.exception))
                s.proc = None


class Quotas(unittest.TestCase):
    def test_meshes_bytes_vertices_rate_and_concurrency(self):
        keys = {n: new_key() for n in ("small", "bytes", "slow", "free", "busy")}
        one_grid = 24 + 24 * 25 + 12 * 32  # canonical bytes of grid(4, 4)
        kf = KeyFile({
            "clients": [entry(n, k, "write") for n, k in keys.items()],
            "defaults": {"requests_per_second": 0},
            "limits": {"small": {"max_meshes": 2, "max_vertices": 100},
                       "bytes": {"max_stored_bytes": one_grid + 100},
                       "slow": {"requests_per_second": 0.2, "burst": 2},
                       "busy": {"max_inflight_queries": 1, "max_concurrent_prepares": 1}}})
        with Server("--api-keys", str(kf.path)) as s:
            def up(who, mesh, fmt=to_off):
                return s.request("POST", "/v1/meshes", fmt(mesh), bearer(keys[who]))

            body = expect_error(self, up("small", SPHERE), 413, "quota_exceeded")
            self.assertIn("max_vertices", body["error"]["message"])
            self.assertIn("162 vertices", body["error"]["message"])
            m1, m2, m3 = (grid(4, 4, offset=(0.0, 0.0, float(k))) for k in range(3))
            first = up("small", m1)
            self.assertEqual(first.status, 201)
            self.assertEqual(up("small", m2).status, 201)
            body = expect_error(self, up("small", m3), 413, "quota_exceeded")
            self.assertIn("max_meshes", body["error"]["message"])
            # Re-uploading a held mesh adds nothing: not over the quota.
            self.assertEqual(up("small", m1, to_obj).status, 200)
            self.assertEqual(s.request("DELETE", f"/v1/meshes/{first.json()['id']}", None,
                                       bearer(keys["small"])).status, 204)
            self.assertEqual(up("small", m3).status, 201)
            # Other clients are unaffected by small's quota.
            self.assertEqual(up("free", SPHERE).status, 201)

            self.assertEqual(up("bytes", m1).status, 201)
            self.assertEqual(up("bytes", m1).json()["stored_bytes"], one_grid)
            body = expect_error(self, up("bytes", m2), 413, "quota_exceeded")
            self.assertIn("max_stored_bytes", body["error"]["message"])

            # Rate: a bucket of 2, refilled at 0.2/s: of 5 quick requests, the
            # first 2 pass and the rest wait (5 s per token).
            results = [s.request("GET", "/v1/meshes", None, bearer(keys["slow"])) for _ in range(5)]
            self.assertEqual([r.status for r in results[:2]], [200, 200])
            limited = [r for r in results if r.status == 429]
            self.assertGreaterEqual(len(limited), 2, results)
            for r in limited:
                body = expect_error(self, r, 429, "rate_limited")
                self.assertIn("requests_per_second", body["error"]["message"])
                self.assertGreaterEqual(int(r.headers["retry-after"]), 1)
            self.assertEqual(s.request("GET", "/v1/meshes", None, bearer(keys["free"])).status, 200)

            # Concurrency: one query and one upload in progress at a time.
            mid = up("busy", icosphere(5)).json()["id"]
            results = all_at_once(8, lambda k: s.request(
                "POST", f"/v1/meshes/{mid}/distance",
                json.dumps({"source_sets": [[k + j] for j in range(16)]}), bearer(keys["busy"])))
            self.assertEqual({r.status for r in results}, {200, 429}, results)
            for r in results:
                if r.status == 429:
                    body = expect_error(self, r, 429, "concurrency_limit")
                    self.assertIn("max_inflight_queries", body["error"]["message"])
                    self.assertEqual(r.headers.get("retry-after"), "1")
            uploads = [to_off(icosphere(4, radius=1.0 + k)) for k in range(4)]
            results = all_at_once(
                4, lambda k: s.request("POST", "/v1/meshes", uploads[k], bearer(keys["busy"])))
            self.assertEqual({r.status for r in results}, {201, 429}, results)
            for r in results:
                if r.status == 429:
                    body = expect_error(self, r, 429, "concurrency_limit")
                    self.assertIn("max_concurrent_prepares", body["error"]["message"])


def all_at_once(n, send):
    """send(0..n-1) from n threads released together by a barrier; the results in order."""
    barrier = threading.Barrier(n)

    def run(k):
        barrier.wait()
        return send(k)

    with ThreadPoolExecutor(n) as pool:
        return list(pool.map(run, range(n)))


def make_certificate(directory):
    cert, key = directory / "cert.pem", directory / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-days", "1",
                    "-subj", "/CN=127.0.0.1", "-addext", "subjectAltName=IP:127.0.0.1",
                    "-keyout", str(key), "-out", str(cert)], check=True, capture_output=True)
    return cert, key


class Https(unittest.TestCase):
    def test_tls_with_a_self_signed_certificate(self):
        with tempfile.TemporaryDirectory() as d:
            d = pathlib.Path(d)
            cert, key = make_certificate(d)
            api_key = new_key()
            kf = KeyFile({"clients": [entry("alice", api_key, "write")]})
            with Server("--api-keys", str(kf.path), "--tls-cert", str(cert), "--tls-key", str(key),
                        tls_ca=str(cert)) as s:
                self.assertTrue(s.url.startswith("https://"))
                r = s.request("POST", "/v1/meshes", to_off(SPHERE), bearer(api_key))
                self.assertEqual(r.status, 201, r)
                mid = r.json()["id"]
                r = s.request("POST", f"/v1/meshes/{mid}/distance", b'{"sources": [0]}',
                              bearer(api_key))
                self.assertEqual(r.status, 200)
                self.assertEqual(r.json()["distances"][0], 0)
                expect_error(self, s.request("GET", "/v1/meshes"), 401, "unauthorized")
                # Without trusting that certificate the handshake fails.
                import http.client
                conn = http.client.HTTPSConnection("127.0.0.1", s.port, timeout=10,
                                                   context=ssl.create_default_context())
                with self.assertRaises(ssl.SSLCertVerificationError):
                    conn.request("GET", "/healthz")
                conn.close()
                # Plain HTTP to the TLS port gets no HTTP answer.
                plain = http.client.HTTPConnection("127.0.0.1", s.port, timeout=10)
                with self.assertRaises((http.client.HTTPException, ConnectionError, OSError)):
                    plain.request("GET", "/healthz")
                    plain.getresponse()
                plain.close()
                # curl, as the README shows it.
                out = subprocess.run(["curl", "-sS", "--fail-with-body", "--cacert", str(cert),
                                      "-H", f"Authorization: Bearer {api_key}",
                                      f"{s.url}/v1/meshes"], capture_output=True, timeout=30)
                self.assertEqual(out.returncode, 0, out.stderr)
                self.assertEqual(json.loads(out.stdout)["count"], 1)

    def test_bad_certificate_refuses_to_start(self):
        with tempfile.TemporaryDirectory() as d:
            bogus = pathlib.Path(d) / "bogus.pem"
            bogus.write_text("not a certificate\n")
            s = Server("--tls-cert", str(bogus), "--tls-key", str(bogus))
            with self.assertRaises(RuntimeError):
                s.start(timeout=10)
            s.proc = None


class Keygen(unittest.TestCase):
    def test_keygen_prints_a_working_key_and_its_entry(self):
        self.assertTrue(CLI_BIN, "set HEATGEO_CLI_BIN to the heatgeo binary")
        out = subprocess.run([CLI_BIN, "keygen", "acme", "--role", "write"], capture_output=True,
                             check=True, text=True)
        key, line = out.stdout.splitlines()
        self.assertRegex(key, r"^hg_[A-Za-z0-9_-]{43}$")  # 256 random bits, base64url
        e = json.loads(line)
        self.assertEqual(e, {"name": "acme", "role": "write",
                             "key_sha256": hashlib.sha256(key.encode()).hexdigest()})
        other = subprocess.run([CLI_BIN, "keygen", "acme"], capture_output=True, check=True,
                               text=True).stdout.splitlines()
        self.assertNotEqual(other[0], key)
        self.assertEqual(json.loads(other[1])["role"], "read")
        bad = subprocess.run([CLI_BIN, "keygen", "../etc"], capture_output=True, text=True)
        self.assertEqual(bad.returncode, 1)
        self.assertIn("invalid_input", bad.stderr)
        kf = KeyFile({"clients": [e, json.loads(other[1])]})
        with Server("--api-keys", str(kf.path)) as s:
            self.assertEqual(s.request("POST", "/v1/meshes", to_off(SPHERE), bearer(key)).status, 201)
            expect_error(self, s.request("POST", "/v1/meshes", to_off(SPHERE), bearer(other[0])),
                         403, "forbidden")


if __name__ == "__main__":
    unittest.main(verbosity=2)
