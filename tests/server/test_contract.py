"""The server against proto/openapi.yaml, from the wire: every response of a
scenario that calls every endpoint (successes and the errors a caller can
cause) must be an operation of the document, with a status it lists and no
header it does not declare, and every error code must be in the Error
schema's list. A route, status, header or code added to the server without
the document fails here."""

import hashlib
import json
import pathlib
import secrets
import re
import tempfile
import unittest

from harness import Server, SCHEMAS, grid, icosphere, openapi, to_off

# Headers that belong to the transport rather than to an operation.
TRANSPORT = {"content-type", "content-length", "connection", "keep-alive", "date",
             "transfer-encoding", "content-encoding", "vary", "accept-ranges"}


class Contract(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.doc = openapi()
        cls.common = {h.lower() for h in cls.doc["x-heatgeo-common-headers"]}
        error = SCHEMAS["error.json"]["properties"]["error"]
        cls.codes = set(error["properties"]["code"]["enum"])
        cls.templates = []
        for path, item in cls.doc["paths"].items():
            pattern = "^" + re.sub(r"\\\{[^}]+\\\}", "[^/]+", re.escape(path)) + "$"
            cls.templates.append((re.compile(pattern), path, item))
        cls.web = tempfile.TemporaryDirectory()
        (pathlib.Path(cls.web.name) / "index.html").write_text("<!doctype html><title>t</title>")
        cls.server = Server("--replica-name", "r1", "--cors-origins", "*",
                            "--web-root", cls.web.name).__enter__()

    @classmethod
    def tearDownClass(cls):
        cls.server.__exit__(None, None, None)
        cls.web.cleanup()

    def path_item(self, path):
        bare = path.split("?", 1)[0]
        for pattern, template, item in self.templates:
            if pattern.match(bare):
                return template, item
        self.fail(f"no path of proto/openapi.yaml matches {bare}")

    def operation(self, method, path):
        template, item = self.path_item(path)
        op = item.get(method.lower()) or (item.get("get") if method == "HEAD" else None)
        self.assertIsNotNone(op, f"{method} {template} is not in proto/openapi.yaml")
        return template, op

    def methods(self, item):
        names = {m.upper() for m in item if m in ("get", "post", "put", "delete", "patch")}
        return names | ({"HEAD"} if "GET" in names else set())

    def resolve(self, node):
        while isinstance(node, dict) and "$ref" in node:
            ref = node["$ref"]
            self.assertTrue(ref.startswith("#/"), ref)
            node = self.doc
            for part in ref[2:].split("/"):
                node = node[part]
        return node

    def call(self, method, path, body=None, headers=None, expect=None):
        r = self.server.request(method, path, body, headers or {})
        if expect is not None:
            self.assertEqual(r.status, expect, r)
        template, op = self.operation(method, path)
        responses = op["responses"]
        key = str(r.status) if str(r.status) in responses else "default"
        self.assertIn(key, responses, f"{method} {template} answered {r.status}, not documented")
        declared = {h.lower() for h in self.resolve(responses[key]).get("headers", {})}
        for name in r.headers:
            if name in TRANSPORT or name in self.common or name.startswith("access-control-"):
                continue
            self.assertIn(name, declared,
                          f"{method} {template} {r.status}: header {name} is not documented")
        if r.status >= 400 and method != "HEAD":
            code = r.json()["error"]["code"]
            self.assertIn(code, self.codes, f"error code {code} is not in schemas/error.json")
        return r

    def test_every_endpoint_answers_as_documented(self):
        sphere = to_off(icosphere(2))
        up = self.call("POST", "/v1/meshes", sphere, expect=201)
        mid = up.json()["id"]
        self.call("POST", "/v1/meshes", sphere, expect=200)
        self.call("GET", "/v1/meshes", expect=200)
        self.call("GET", f"/v1/meshes/{mid}", expect=200)
        self.call("HEAD", f"/v1/meshes/{mid}", expect=200)
        self.call("POST", f"/v1/meshes/{mid}/prepare", expect=200)
        q = {"Content-Type": "application/json"}
        self.call("POST", f"/v1/meshes/{mid}/distance", json.dumps({"sources": [0]}), q, 200)
        self.call("POST", f"/v1/meshes/{mid}/distance", json.dumps({"source_sets": [[0], [1]]}),
                  dict(q, Accept="application/octet-stream"), 200)
        self.call("POST", f"/v1/meshes/{mid}/distance", json.dumps({"sources": [0]}),
                  dict(q, Accept="application/octet-stream"), 200)
        self.call("GET", f"/v1/meshes/{mid}/geometry", expect=200)
        for path in ("/healthz", "/readyz", "/metrics", "/v1/openapi.yaml", "/"):
            self.call("GET", path, expect=200)
        self.call("DELETE", f"/v1/meshes/{mid}", expect=204)

    def test_errors_a_caller_can_cause_are_documented(self):
        mid = self.call("POST", "/v1/meshes", to_off(grid(3, 3)), expect=201).json()["id"]
        q = {"Content-Type": "application/json"}
        self.call("POST", "/v1/meshes", b"OFF\n3 1 0\n0 0 0\n", expect=400)
        self.call("POST", "/v1/meshes?format=vrml", b"1 2 3", expect=415)
        self.call("POST", "/v1/meshes", b"OFF\n3 1 0\n0 0 0\n1 0 0\nnan 1 0\n3 0 1 2\n",
                  {"Content-Type": "application/off"})
        self.call("GET", "/v1/meshes/" + "0" * 64, expect=404)
        self.call("POST", f"/v1/meshes/{'0' * 64}/distance", json.dumps({"sources": [0]}), q, 404)
        self.call("POST", f"/v1/meshes/{mid}/distance", b"{not json", q, 400)
        self.call("POST", f"/v1/meshes/{mid}/distance", json.dumps({"sources": [99]}), q, 422)
        self.call("POST", f"/v1/meshes/{mid}/distance", json.dumps({"sources": []}), q, 400)
        # A method the document does not list for a path: 405, and Allow
        # names exactly the documented ones.
        for method, path in (("PUT", f"/v1/meshes/{mid}"), ("DELETE", "/v1/meshes"),
                             ("GET", f"/v1/meshes/{mid}/distance"), ("POST", "/healthz")):
            r = self.server.request(method, path, b"", {})
            self.assertEqual(r.status, 405, (method, path, r))
            _, item = self.path_item(path)
            allowed = {m.strip() for m in r.headers["allow"].split(",")}
            self.assertEqual(allowed - {"OPTIONS"}, self.methods(item), (method, path))
            self.assertIn(r.json()["error"]["code"], self.codes)
        self.call("POST", "/v1/meshes", b"x" * 64, {"Content-Encoding": "compress"}, 415)

    def test_key_and_rate_errors_are_documented(self):
        writer, reader = ("hg_" + secrets.token_urlsafe(32) for _ in range(2))
        entry = lambda key, role: {"name": "alice", "role": role,  # noqa: E731
                                   "key_sha256": hashlib.sha256(key.encode()).hexdigest()}
        with tempfile.TemporaryDirectory() as tmp:
            keys = pathlib.Path(tmp) / "keys.json"
            keys.write_text(json.dumps({"clients": [entry(writer, "write"), entry(reader, "read")],
                                        "limits": {"alice": {"requests_per_second": 0.2,
                                                             "burst": 3}}}))
            keyed = Server("--api-keys", str(keys)).__enter__()
            try:
                main, self.server = self.server, keyed
                self.call("GET", "/v1/meshes", expect=401)
                self.call("POST", "/v1/meshes", to_off(grid(2, 2)),
                          {"Authorization": f"Bearer {reader}"}, 403)
                statuses = [self.call("GET", "/v1/meshes", None,
                                      {"Authorization": f"Bearer {writer}"}).status
                            for _ in range(4)]
                self.assertIn(429, statuses)
            finally:
                self.server = main
                keyed.__exit__(None, None, None)

    def test_every_documented_code_is_a_word_of_the_error_schema(self):
        # The codes the responses' descriptions name are in the schema's list.
        text = json.dumps(self.doc["components"]["responses"])
        for code in re.findall(r"\(([a-z_, ]+)\)", text):
            for c in code.split(", "):
                if re.fullmatch(r"[a-z]+(_[a-z]+)+|[a-z]+", c) and "_" in c:
                    self.assertIn(c, self.codes)


if __name__ == "__main__":
    unittest.main(verbosity=2)
