"""The heatgeo HTTP client: the standard library's http.client, one connection
per call, JSON by default and float32 binary transfers on request."""

from __future__ import annotations

import gzip
import http.client
import json
import math
import os
import struct
import time
import urllib.parse
from dataclasses import dataclass, field
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Tuple, Union

try:  # numpy is optional: binary transfers then return arrays
    import numpy as _np
except ImportError:  # pragma: no cover - exercised where numpy is absent
    _np = None

__all__ = ["ApiError", "Client", "Mesh", "Position", "SurfacePoint"]

# How many times a 429 or 503 is retried, and the longest wait honoured from
# one Retry-After: a client that waits minutes for an overloaded server is
# worse than one that reports the overload.
DEFAULT_RETRIES = 3
DEFAULT_MAX_RETRY_WAIT = 30.0
_RETRY_STATUSES = (429, 503)

# Files at least this large are uploaded with Prefer: respond-async and then
# polled until prepared: about 300k vertices in binary PLY, whose preparation
# can take longer than a proxy or the server's request timeout lets a
# connection sit idle.
ASYNC_UPLOAD_BYTES = 16 << 20
# wait_until_ready's polling: the first interval, growing by half each time
# up to the longest.
DEFAULT_POLL = 0.2
MAX_POLL = 5.0


class ApiError(Exception):
    """An error answered by the server (or a response the client cannot read).

    status: the HTTP status (0 when no response arrived);
    code: the server's stable error code (``not_found``, ``invalid_input``, ...);
    message: the server's human-readable message;
    request_id: the response's X-Request-Id, for the server's log;
    retry_after: seconds the server asked to wait (429, 503), else None.
    """

    def __init__(self, status: int, code: str, message: str,
                 request_id: Optional[str] = None, retry_after: Optional[float] = None):
        super().__init__(f"{status} {code}: {message}")
        self.status = status
        self.code = code
        self.message = message
        self.request_id = request_id
        self.retry_after = retry_after


@dataclass(frozen=True)
class SurfacePoint:
    """A point on a face: barycentric weights on its three corners, in the
    order of the face's vertices (normalized by the server)."""

    face: int
    bary: Tuple[float, float, float]

    def to_json(self) -> Dict[str, Any]:
        return {"face": int(self.face), "bary": [float(b) for b in self.bary]}


@dataclass(frozen=True)
class Position:
    """A point in space as a source or target: it stands for the closest
    point of the surface (as ``Client.nearest`` finds it)."""
    x: float
    y: float
    z: float

    def to_json(self) -> Dict[str, Any]:
        return {"point": [float(self.x), float(self.y), float(self.z)]}


Source = Union[int, SurfacePoint, Position, Mapping[str, Any]]


@dataclass(frozen=True)
class Mesh:
    """A stored mesh: its content-derived ID, its size, and the server's record."""

    id: str
    vertices: int
    faces: int
    created: Optional[bool] = None  # uploads only: whether this call stored it
    record: Dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    @property
    def state(self) -> str:
        """``ready``, ``preparing`` or ``failed`` (records without the field: ready)."""
        return str(self.record.get("state", "ready"))

    @property
    def phase(self) -> Optional[str]:
        """While preparing: the step it is in (``queued``, ``analysis``, ...)."""
        return self.record.get("phase")

    @property
    def progress(self) -> Optional[float]:
        """While preparing: the estimated share done, 0 to 1."""
        p = self.record.get("progress")
        return None if p is None else float(p)

    @classmethod
    def from_json(cls, j: Mapping[str, Any]) -> "Mesh":
        return cls(id=j["id"], vertices=int(j["vertices"]), faces=int(j["faces"]),
                   created=j.get("created"), record=dict(j))


def _source_json(s: Source) -> Any:
    if isinstance(s, (SurfacePoint, Position)):
        return s.to_json()
    if isinstance(s, Mapping):
        return dict(s)
    if isinstance(s, bool) or not isinstance(s, int):
        try:
            index = int(s)  # numpy integers
        except (TypeError, ValueError):
            raise TypeError(f"a source is a vertex index or a SurfacePoint, not {s!r}") from None
        if index != s:
            raise TypeError(f"a vertex index must be whole, not {s!r}")
        return index
    return s


def _sources_json(sources: Iterable[Source]) -> List[Any]:
    return [_source_json(s) for s in sources]


class _Response:
    def __init__(self, status: int, headers: Dict[str, str], body: bytes):
        self.status = status
        self.headers = headers
        self.body = body

    def json(self) -> Any:
        return json.loads(self.body.decode("utf-8"))


class Client:
    """A heatgeo server at ``base_url`` (``http://host:port`` or ``https://...``).

    api_key: sent as ``Authorization: Bearer <key>`` when the server has keys.
    timeout: seconds for each request's connect and each socket read.
    retries: how often a 429 or 503 answer is retried, waiting its
    Retry-After (at most ``max_retry_wait`` seconds each; 1 s when absent).
    """

    def __init__(self, base_url: str, api_key: Optional[str] = None, timeout: float = 60.0,
                 retries: int = DEFAULT_RETRIES, max_retry_wait: float = DEFAULT_MAX_RETRY_WAIT):
        parsed = urllib.parse.urlsplit(base_url)
        if parsed.scheme not in ("http", "https") or not parsed.hostname:
            raise ValueError(f"base_url must be http://host[:port] or https://..., not {base_url!r}")
        self._https = parsed.scheme == "https"
        self._host = parsed.hostname
        self._port = parsed.port
        self._prefix = parsed.path.rstrip("/")
        self.api_key = api_key
        self.timeout = timeout
        self.retries = max(0, int(retries))
        self.max_retry_wait = max_retry_wait

    # ------------------------------------------------------------ meshes

    def upload(self, path_or_bytes: Union[str, os.PathLike, bytes], format: Optional[str] = None,
               wait: bool = True, timeout: Optional[float] = None, **options: Any) -> Mesh:
        """Stores and prepares a mesh file (OFF, OBJ, PLY, STL, JSON or raw);
        returns its record. The same mesh with the same options gets the same
        ID whatever the file format (``created`` is False the second time).

        format: the file format; default: the server sniffs it (and a path's
        extension is sent when it names one). options: ``time_factor``,
        ``boundary`` (neumann | dirichlet | average), ``laplacian`` (auto |
        cotan | intrinsic_delaunay | intrinsic_delaunay_refined).

        wait=True returns once the mesh is prepared; a file of
        ``ASYNC_UPLOAD_BYTES`` (16 MiB) or more then goes asynchronously and
        is polled (``wait_until_ready``, with ``timeout``), so no connection
        sits through a long preparation. wait=False always uploads
        asynchronously and returns as soon as the mesh is stored: its
        ``state`` is then usually ``preparing``.
        """
        if isinstance(path_or_bytes, (bytes, bytearray, memoryview)):
            body = bytes(path_or_bytes)
        else:
            path = os.fspath(path_or_bytes)
            with open(path, "rb") as f:
                body = f.read()
            if format is None:
                ext = os.path.splitext(path)[1].lower().lstrip(".")
                if ext in ("off", "obj", "ply", "stl", "json", "raw"):
                    format = ext
        query = {k: _option_text(v) for k, v in options.items() if v is not None}
        if format is not None:
            query["format"] = format
        path = "/v1/meshes" + ("?" + urllib.parse.urlencode(query) if query else "")
        headers = {"Content-Type": "application/octet-stream"}
        asynchronous = not wait or len(body) >= ASYNC_UPLOAD_BYTES
        if asynchronous:
            headers["Prefer"] = "respond-async"
        r = self._call("POST", path, body, headers)
        mesh = Mesh.from_json(r.json())
        if not (asynchronous and wait) or mesh.state == "ready":
            return mesh
        ready = self.wait_until_ready(mesh.id, timeout=timeout)
        return Mesh(ready.id, ready.vertices, ready.faces, mesh.created, ready.record)

    def wait_until_ready(self, id: Union[str, Mesh], timeout: Optional[float] = None,
                         poll: float = DEFAULT_POLL) -> Mesh:
        """Polls the mesh's record until its preparation ends; returns the
        record once ``ready``. The interval starts at ``poll`` seconds and
        grows by half each time, up to 5 s.

        Raises ApiError (the failure's status and code) when it ``failed``,
        and TimeoutError when ``timeout`` seconds pass first (None: no limit).
        """
        deadline = None if timeout is None else time.monotonic() + timeout
        interval = max(poll, 0.01)
        while True:
            mesh = self.mesh(id)
            if mesh.state == "failed":
                e = mesh.record.get("error") or {}
                raise ApiError(int(mesh.record.get("error_status", 0)),
                               str(e.get("code", "failed")), str(e.get("message", "")))
            if mesh.state != "preparing":
                return mesh
            if deadline is not None:
                left = deadline - time.monotonic()
                if left <= 0:
                    raise TimeoutError(f"mesh {mesh.id} still preparing after {timeout} s "
                                       f"({mesh.phase}, {100 * (mesh.progress or 0):.0f}%)")
                interval = min(interval, left)
            time.sleep(interval)
            interval = min(interval * 1.5, MAX_POLL)

    def meshes(self) -> List[Mesh]:
        """The caller's stored meshes."""
        return [Mesh.from_json(m) for m in self._call("GET", "/v1/meshes").json()["meshes"]]

    def mesh(self, id: str) -> Mesh:
        """One stored mesh's record (options, validation report, cache state)."""
        return Mesh.from_json(self._call("GET", f"/v1/meshes/{_mesh_id(id)}").json())

    def delete(self, id: str) -> None:
        """Removes a mesh from the server's disk and memory."""
        self._call("DELETE", f"/v1/meshes/{_mesh_id(id)}")

    def prepare(self, id: str) -> Dict[str, Any]:
        """Prepares a stored mesh on the server that answers (idempotent)."""
        return self._call("POST", f"/v1/meshes/{_mesh_id(id)}/prepare").json()

    def geometry(self, id: str) -> Tuple[List[Tuple[float, float, float]],
                                         List[Tuple[int, int, int]]]:
        """The stored mesh's vertices (float32 precision) and triangles, in the
        server's face order (face i is the ``face`` of a SurfacePoint)."""
        body = self._call("GET", f"/v1/meshes/{_mesh_id(id)}/geometry").body
        if len(body) < 24 or body[:4] != b"HGEO":
            raise ApiError(0, "bad_response", "geometry is not in the raw framing")
        _, _, _, nv, nf = struct.unpack_from("<5I", body, 4)
        if len(body) != 24 + 12 * nv + 12 * nf:
            raise ApiError(0, "bad_response", "geometry has the wrong length")
        xyz = struct.unpack_from(f"<{3 * nv}f", body, 24)
        idx = struct.unpack_from(f"<{3 * nf}I", body, 24 + 12 * nv)
        verts = [tuple(xyz[3 * i:3 * i + 3]) for i in range(nv)]
        faces = [tuple(idx[3 * i:3 * i + 3]) for i in range(nf)]
        return verts, faces  # type: ignore[return-value]

    # ------------------------------------------------------------ queries

    def distance(self, id: str, sources: Sequence[Source], targets: Optional[Sequence[Source]] = None,
                 binary: Optional[bool] = None, method: Optional[str] = None) -> Any:
        """Geodesic distance from the nearest of ``sources`` to every vertex (in
        vertex order) or to each of ``targets``; ``math.inf`` where no source
        reaches (another component).

        binary: transfer float32 instead of JSON (default: when numpy is
        installed, which then returns a numpy array; otherwise a list of
        floats in double precision).
        method: ``"auto"`` (the server's default: exact where the mesh's
        accuracy check found the heat method over its bounds, see the mesh's
        ``accuracy``), ``"heat"`` or ``"exact"`` (exact polyhedral
        geodesics: slower, within the server's exact limits).
        """
        payload: Dict[str, Any] = {"sources": _sources_json(sources)}
        if method is not None:
            payload["method"] = method
        if targets is not None:
            payload["targets"] = _sources_json(targets)
        fields = self._distances(id, payload, binary)
        return fields[0]

    def distance_batch(self, id: str, source_sets: Sequence[Sequence[Source]],
                       targets: Optional[Sequence[Source]] = None,
                       binary: Optional[bool] = None, method: Optional[str] = None) -> Any:
        """One distance field per source set, in one batched solve on the server
        (cheaper per set than separate calls). A list of fields (or, binary
        with numpy, a 2-D array with one row per set). method: as distance()."""
        payload: Dict[str, Any] = {"source_sets": [_sources_json(s) for s in source_sets]}
        if method is not None:
            payload["method"] = method
        if targets is not None:
            payload["targets"] = _sources_json(targets)
        return self._distances(id, payload, binary)

    def path(self, id: str, source: Source, targets: Sequence[Source],
             method: Optional[str] = None) -> List[Any]:
        """A geodesic path on the surface from ``source`` to each of ``targets``
        (one distance query serves them all): a dict with ``length`` and
        ``points`` (each ``face``, ``bary``, ``xyz``, source first), or None
        for a target no path reaches (another component). ``method="exact"``
        traces them on exact distances (slower; the server bounds it)."""
        payload: Dict[str, Any] = {"source": _source_json(source), "targets": _sources_json(targets)}
        if method is not None:
            payload["method"] = method
        r = self._call("POST", f"/v1/meshes/{_mesh_id(id)}/path", json.dumps(payload).encode(),
                       {"Content-Type": "application/json"})
        return list(r.json()["paths"])

    def _distances(self, id: str, payload: Dict[str, Any], binary: Optional[bool]) -> Any:
        if binary is None:
            binary = _np is not None
        path = f"/v1/meshes/{_mesh_id(id)}/distance"
        headers = {"Content-Type": "application/json"}
        if binary:
            headers["Accept"] = "application/octet-stream"
        r = self._call("POST", path, json.dumps(payload).encode(), headers)
        if not binary:
            j = r.json()
            fields = [f["distances"] for f in j["fields"]] if "fields" in j else [j["distances"]]
            return [[math.inf if x is None else float(x) for x in f] for f in fields]
        try:
            count = int(r.headers["x-heatgeo-count"])
            nfields = int(r.headers["x-heatgeo-fields"])
        except (KeyError, ValueError):
            raise ApiError(r.status, "bad_response", "binary distances without their shape") from None
        if len(r.body) != 4 * count * nfields:
            raise ApiError(r.status, "bad_response", "binary distances of the wrong length")
        if _np is not None:
            return _np.frombuffer(r.body, dtype="<f4").reshape(nfields, count).astype(_np.float64)
        values = struct.unpack(f"<{count * nfields}f", r.body)
        return [list(values[k * count:(k + 1) * count]) for k in range(nfields)]

    def nearest(self, id: str, points: Sequence[Sequence[float]]) -> List[Dict[str, Any]]:
        """The closest surface point to each of ``points`` ([x, y, z] each):
        a list of ``{"face", "bary", "xyz", "distance"}``, in order; on a
        point cloud ``{"vertex", "xyz", "distance"}``, the nearest cloud point."""
        payload = {"points": [[float(c) for c in p] for p in points]}
        r = self._call("POST", f"/v1/meshes/{_mesh_id(id)}/nearest", json.dumps(payload).encode(),
                       {"Content-Type": "application/json"})
        return r.json()["points"]

    def table(self, id: str, sources: Sequence[Source],
              targets: Optional[Sequence[Source]] = None, binary: Optional[bool] = None,
              method: Optional[str] = None) -> Any:
        """Row i: the distances from ``sources[i]`` alone to every target
        (``targets`` defaults to ``sources``); ``math.inf`` where unreachable.

        binary: transfer float32 instead of JSON (default: when numpy is
        installed, which then returns a 2-D numpy array; otherwise a list of
        rows).
        method: as for :meth:`distance`; with ``"exact"`` every row is an
        exact run, the whole table within the server's exact time limit.
        """
        if binary is None:
            binary = _np is not None
        payload: Dict[str, Any] = {"sources": _sources_json(sources)}
        if method is not None:
            payload["method"] = method
        if targets is not None:
            payload["targets"] = _sources_json(targets)
        headers = {"Content-Type": "application/json"}
        if binary:
            headers["Accept"] = "application/octet-stream"
        r = self._call("POST", f"/v1/meshes/{_mesh_id(id)}/table", json.dumps(payload).encode(),
                       headers)
        try:
            rows = int(r.headers["x-heatgeo-rows"])
            cols = int(r.headers["x-heatgeo-cols"])
        except (KeyError, ValueError):
            raise ApiError(r.status, "bad_response", "a table without its shape") from None
        if not binary:
            try:
                j = r.json()
            except ValueError:
                raise ApiError(r.status, "bad_response", "a truncated table") from None
            return [[math.inf if x is None else float(x) for x in row] for row in j["distances"]]
        if len(r.body) != 4 * rows * cols:
            raise ApiError(r.status, "bad_response", "a truncated table")
        if _np is not None:
            return _np.frombuffer(r.body, dtype="<f4").reshape(rows, cols).astype(_np.float64)
        values = struct.unpack(f"<{rows * cols}f", r.body)
        return [list(values[i * cols:(i + 1) * cols]) for i in range(rows)]

    # ------------------------------------------------------------ operations

    def healthy(self) -> bool:
        """Whether the server process answers /healthz."""
        return self._status("/healthz") == 200

    def ready(self) -> bool:
        """Whether the server is ready to serve (/readyz 200)."""
        return self._status("/readyz") == 200

    def _status(self, path: str) -> int:
        try:
            return self._send("GET", path, None, {}).status
        except OSError:
            return 0

    # ------------------------------------------------------------ transport

    def _call(self, method: str, path: str, body: Optional[bytes] = None,
              headers: Optional[Dict[str, str]] = None) -> _Response:
        """Sends a request; retries 429 and 503 as Retry-After says (bounded);
        raises ApiError for any other status of 400 and above."""
        attempt = 0
        while True:
            r = self._send(method, path, body, headers or {})
            if r.status < 400:
                return r
            error = _api_error(r)
            if r.status not in _RETRY_STATUSES or attempt >= self.retries:
                raise error
            wait = error.retry_after if error.retry_after is not None else 1.0
            time.sleep(min(max(wait, 0.0), self.max_retry_wait))
            attempt += 1

    def _send(self, method: str, path: str, body: Optional[bytes],
              headers: Dict[str, str]) -> _Response:
        h = {"Accept-Encoding": "gzip", "User-Agent": "heatgeo-python/0.1"}
        h.setdefault("Accept", "application/json")
        h.update(headers)
        if self.api_key:
            h["Authorization"] = f"Bearer {self.api_key}"
        cls = http.client.HTTPSConnection if self._https else http.client.HTTPConnection
        conn = cls(self._host, self._port, timeout=self.timeout)
        try:
            conn.request(method, self._prefix + path, body=body, headers=h)
            resp = conn.getresponse()
            data = resp.read()
            names = {k.lower(): v for k, v in resp.getheaders()}
        finally:
            conn.close()
        if names.get("content-encoding") == "gzip":
            data = gzip.decompress(data)
        return _Response(resp.status, names, data)


def _api_error(r: _Response) -> ApiError:
    code, message = "http_error", f"HTTP {r.status}"
    try:
        e = r.json()["error"]
        code, message = str(e["code"]), str(e["message"])
    except (ValueError, KeyError, TypeError):
        pass
    retry_after = None
    if "retry-after" in r.headers:
        try:
            retry_after = float(r.headers["retry-after"])
        except ValueError:
            retry_after = None
    return ApiError(r.status, code, message, r.headers.get("x-request-id"), retry_after)


def _mesh_id(id: Any) -> str:
    text = id.id if isinstance(id, Mesh) else str(id)
    return urllib.parse.quote(text, safe="")


def _option_text(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)
