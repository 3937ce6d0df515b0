"""Shared helpers for the server tests: start the real heatgeo-server binary on
a free loopback port with a temporary data directory, talk HTTP to it, make
small meshes, and check responses against the JSON Schemas in proto/."""

import gzip
import http.client
import json
import math
import os
import pathlib
import signal
import socket
import ssl
import subprocess
import tempfile
import time

import jsonschema
import yaml

SOURCE_DIR = pathlib.Path(__file__).resolve().parents[2]
SCHEMA_DIR = SOURCE_DIR / "proto" / "schemas"
SERVER_BIN = os.environ.get("HEATGEO_SERVER_BIN", "")


# ---------------------------------------------------------------- schemas

def _load_schemas():
    """Every schema by file name and by file URI: their $refs name files
    beside them, so a schema's base URI is its own file's."""
    store = {}
    for path in SCHEMA_DIR.glob("*.json"):
        schema = json.loads(path.read_text())
        store[path.name] = schema
        store[path.resolve().as_uri()] = schema
    return store


SCHEMAS = _load_schemas()


def validate(instance, schema_name):
    """Raises jsonschema.ValidationError when `instance` breaks proto/schemas/<schema_name>."""
    schema = SCHEMAS[schema_name]
    resolver = jsonschema.RefResolver(base_uri=(SCHEMA_DIR / schema_name).resolve().as_uri(),
                                      referrer=schema,
                                      store={k: v for k, v in SCHEMAS.items() if "/" in k})
    jsonschema.Draft202012Validator(schema, resolver=resolver,
                                    format_checker=jsonschema.FormatChecker()).validate(instance)


def openapi():
    return yaml.safe_load((SOURCE_DIR / "proto" / "openapi.yaml").read_text())


# ---------------------------------------------------------------- meshes

def icosphere(level, radius=1.0):
    t = (1 + 5 ** 0.5) / 2
    verts = [(-1, t, 0), (1, t, 0), (-1, -t, 0), (1, -t, 0), (0, -1, t), (0, 1, t),
             (0, -1, -t), (0, 1, -t), (t, 0, -1), (t, 0, 1), (-t, 0, -1), (-t, 0, 1)]
    faces = [(0, 11, 5), (0, 5, 1), (0, 1, 7), (0, 7, 10), (0, 10, 11), (1, 5, 9), (5, 11, 4),
             (11, 10, 2), (10, 7, 6), (7, 1, 8), (3, 9, 4), (3, 4, 2), (3, 2, 6), (3, 6, 8),
             (3, 8, 9), (4, 9, 5), (2, 4, 11), (6, 2, 10), (8, 6, 7), (9, 8, 1)]
    verts = [list(v) for v in verts]
    for _ in range(level):
        cache = {}

        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in cache:
                verts.append([(verts[a][k] + verts[b][k]) / 2 for k in range(3)])
                cache[key] = len(verts) - 1
            return cache[key]

        new = []
        for a, b, c in faces:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        faces = new
    out = []
    for v in verts:
        n = math.sqrt(sum(x * x for x in v))
        out.append([radius * x / n for x in v])
    return out, faces


def grid(nx, ny, width=1.0, height=1.0, offset=(0.0, 0.0, 0.0)):
    verts = [[offset[0] + width * i / nx, offset[1] + height * j / ny, offset[2]]
             for j in range(ny + 1) for i in range(nx + 1)]
    faces = []
    for j in range(ny):
        for i in range(nx):
            a = j * (nx + 1) + i
            b, c, d = a + 1, a + nx + 1, a + nx + 2
            faces += [(a, b, d), (a, d, c)]
    return verts, faces


def concatenate(m1, m2):
    v1, f1 = m1
    v2, f2 = m2
    n = len(v1)
    return v1 + v2, f1 + [(a + n, b + n, c + n) for a, b, c in f2]


def to_off(mesh):
    verts, faces = mesh
    lines = ["OFF", f"{len(verts)} {len(faces)} 0"]
    lines += [" ".join(repr(float(x)) for x in v) for v in verts]
    lines += [f"3 {a} {b} {c}" for a, b, c in faces]
    return ("\n".join(lines) + "\n").encode()


def to_obj(mesh):
    verts, faces = mesh
    lines = ["# written by the heatgeo server tests"]
    lines += ["v " + " ".join(repr(float(x)) for x in v) for v in verts]
    lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
    return ("\n".join(lines) + "\n").encode()


# ---------------------------------------------------------------- server

def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_until(condition, what, timeout=15.0, interval=0.02):
    """Polls condition() until it returns a true value, and returns that value;
    fails with `what` (the state waited for) once `timeout` seconds pass. The
    tests' way to wait for another thread or process, never a fixed sleep."""
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() >= deadline:
            raise AssertionError(f"gave up after {timeout} s waiting for {what}")
        time.sleep(interval)


def accepted_by_server(sock):
    """Whether the server has accept()ed the connection behind our socket
    `sock`: in /proc/net/tcp, the server's end of it (local port = the
    server's, remote port = ours) has an inode once a process holds it; in the
    kernel's accept queue it shows inode 0. IPv4 loopback only."""
    our_port = sock.getsockname()[1]
    server_port = sock.getpeername()[1]
    with open("/proc/net/tcp") as f:
        next(f)
        for line in f:
            fields = line.split()
            local, remote, inode = fields[1], fields[2], int(fields[9])
            if (int(local.rsplit(":", 1)[1], 16) == server_port
                    and int(remote.rsplit(":", 1)[1], 16) == our_port):
                return inode != 0
    return False


class Response:
    def __init__(self, status, headers, body):
        self.status = status
        self.headers = headers  # lowercased names
        self.raw = body

    @property
    def body(self):
        data = self.raw
        if self.headers.get("content-encoding") == "gzip":
            data = gzip.decompress(data)
        return data

    def json(self):
        return json.loads(self.body)

    def __repr__(self):
        return f"<Response {self.status} {self.raw[:300]!r}>"


class Server:
    """The real binary on a free loopback port. Use as a context manager."""

    def __init__(self, *args, data_dir=None, env=None, tls_ca=None, port=None):
        if not SERVER_BIN:
            raise RuntimeError("set HEATGEO_SERVER_BIN to the heatgeo-server binary")
        self._tmp = None
        if data_dir is None:
            self._tmp = tempfile.TemporaryDirectory(prefix="heatgeo-test-")
            data_dir = self._tmp.name
        self.data_dir = pathlib.Path(data_dir)
        self.args = list(args)
        self.env = env
        # With tls_ca (a PEM file), the server is spoken to over HTTPS,
        # verifying its certificate against that file.
        self.tls_ca = tls_ca
        self.proc = None
        self.fixed_port = port  # None: a free port on every start
        self.log_path = self.data_dir.parent / f"{self.data_dir.name}-server.log"

    def start(self, timeout=15):
        self.port = self.fixed_port or free_port()
        self.log = open(self.log_path, "ab")
        env = dict(os.environ)
        # No shutdown drain unless a test asks for one (--drain-seconds or
        # this variable): a stop is then as quick as the requests in flight.
        env.setdefault("HEATGEO_DRAIN_SECONDS", "0")
        env.update(self.env or {})
        self.proc = subprocess.Popen(
            [SERVER_BIN, "--port", str(self.port), "--data-dir", str(self.data_dir), *self.args],
            stdout=self.log, stderr=subprocess.STDOUT, env=env)
        deadline = time.time() + timeout
        while time.time() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"server exited with {self.proc.returncode}: {self.read_log()}")
            try:
                if self.request("GET", "/readyz").status == 200:
                    return self
            except OSError:
                pass  # not listening yet
            time.sleep(0.05)
        raise RuntimeError(f"server did not become ready within {timeout} s: " + self.read_log())

    def wait_log(self, text, timeout=15.0):
        """Waits until the server's log holds `text`."""
        def logged():
            try:
                return text in self.log_path.read_text(errors="replace")
            except OSError:
                return False
        wait_until(logged, f"{text!r} in the server log", timeout)

    def read_log(self):
        try:
            return self.log_path.read_text(errors="replace")[-4000:]
        except OSError:
            return ""

    def stop(self, sig=signal.SIGTERM, timeout=20):
        if self.proc is None:
            return None
        self.proc.send_signal(sig)
        try:
            rc = self.proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            rc = self.proc.wait()
        self.proc = None
        self.log.close()
        return rc

    def kill9(self):
        return self.stop(signal.SIGKILL)

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        if self._tmp is not None:
            self._tmp.cleanup()
        if exc[0] is None and not os.environ.get("HEATGEO_KEEP_LOGS"):
            self.log_path.unlink(missing_ok=True)  # kept when the block failed

    @property
    def url(self):
        return f"{'https' if self.tls_ca else 'http'}://127.0.0.1:{self.port}"

    def connection(self, timeout=30):
        if self.tls_ca:
            context = ssl.create_default_context(cafile=self.tls_ca)
            return http.client.HTTPSConnection("127.0.0.1", self.port, timeout=timeout,
                                               context=context)
        return http.client.HTTPConnection("127.0.0.1", self.port, timeout=timeout)

    def request(self, method, path, body=None, headers=None, timeout=30, conn=None):
        own = conn is None
        conn = conn or self.connection(timeout)
        try:
            conn.request(method, path, body=body, headers=headers or {})
            r = conn.getresponse()
            data = r.read()
            return Response(r.status, {k.lower(): v for k, v in r.getheaders()}, data)
        finally:
            if own:
                conn.close()

    def upload(self, mesh_bytes, query="", headers=None):
        return self.request("POST", "/v1/meshes" + query, mesh_bytes, headers or {})

    def distance(self, mesh_id, payload, headers=None):
        h = {"Content-Type": "application/json"}
        h.update(headers or {})
        return self.request("POST", f"/v1/meshes/{mesh_id}/distance", json.dumps(payload), h)

    def metric(self, name, **labels):
        """The value of one sample in /metrics (0 when absent)."""
        text = self.request("GET", "/metrics").body.decode()
        total = 0.0
        for line in text.splitlines():
            if line.startswith("#") or not line.startswith(name):
                continue
            key, _, value = line.rpartition(" ")
            if key != name and not key.startswith(name + "{"):
                continue
            if all(f'{k}="{v}"' in key for k, v in labels.items()):
                total += float(value)
        return total
