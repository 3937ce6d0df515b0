openapi: 3.1.0
info:
  title: heatgeo
  version: 1.0.0
  summary: Geodesic distances on triangle meshes with the Heat Method.
  description: |
    Upload a mesh once (it is validated, stored durably and prepared), then ask
    for geodesic distances from any sources in milliseconds.

    Every response carries `X-Request-Id` (the client's value when it matches
    `[A-Za-z0-9-]{1,64}`, else a generated one). Every error is
    `{"error": {"code", "message"}}` (schemas/error.json). Responses of 1 KiB or
    more are gzip-compressed when the client sends `Accept-Encoding: gzip`.
    Request bodies may be sent with `Content-Encoding: gzip`, `deflate` or `br`;
    limits apply to the decoded size. A replica started with `--replica-name`
    adds `X-Heatgeo-Replica: <name>` to every response, which tells which
    replica behind a balancer answered.

    **Clients and keys.** Without `--api-keys` the server has one implicit
    local user and no authentication (the security requirement below then
    does not apply). With `--api-keys FILE`, every `/v1/meshes` request needs
    `Authorization: Bearer <key>`: a missing or unknown key is **401**
    (`unauthorized`, with `WWW-Authenticate: Bearer`), a key whose role does
    not allow the operation is **403** (`forbidden`). Roles: `read` queries
    and reads its client's meshes, `write` also uploads and deletes them,
    `admin` may also list every client's meshes (`GET /v1/meshes?all=true`).
    Each client (key-file name) has its own namespace: a mesh belongs to the
    client that uploaded it, IDs include the owner, and another client's mesh
    ID answers exactly like an ID that never existed (**404**, same body) on
    every endpoint, before the body is looked at. Per-client limits from the
    key file: over `max_meshes`, `max_stored_bytes` or `max_vertices` is
    **413** `quota_exceeded`; over `requests_per_second` is **429**
    `rate_limited`; over `max_concurrent_prepares` or `max_inflight_queries`
    is **429** `concurrency_limit`; both 429s carry `Retry-After`. The
    operations endpoints (`/healthz`, `/readyz`, `/metrics`,
    `/v1/openapi.yaml`) and CORS preflights need no key.

    **Server-side failures.** A disk that fills up while an upload is stored
    is **507** `insufficient_storage`: nothing of that upload is kept, and
    the same upload succeeds once there is space. A stored mesh whose bytes
    no longer match its ID (a content hash) is **500** `stored_mesh_corrupt`
    on every endpoint that reads it (`/distance`, `/prepare`, `/geometry`):
    delete it and upload it again. Any other server fault is **500**
    `internal` or `io_error` with a generic message; the detail is in the
    server log under the response's `X-Request-Id`.
  license:
    name: MIT
    identifier: MIT
# Headers on every response, whatever the operation (the description above
# says what each means); tests/server/test_contract.py reads this list.
x-heatgeo-common-headers: [X-Request-Id, X-Heatgeo-Replica, X-Content-Type-Options]
jsonSchemaDialect: https://json-schema.org/draft/2020-12/schema
servers:
  - url: http://127.0.0.1:8080
  - url: https://127.0.0.1:8080
    description: with --tls-cert and --tls-key
security:
  - {}
  - apiKey: []
tags:
  - name: meshes
    description: Upload, list, inspect, prepare and remove meshes.
  - name: queries
    description: Geodesic distances on a stored mesh.
  - name: operations
    description: Liveness, readiness, metrics and this document.
  - name: viewer
    description: The web viewer's static files.
paths:
  /v1/meshes:
    get:
      tags: [meshes]
      operationId: listMeshes
      summary: The caller's stored meshes and their cache state.
      parameters:
        - name: all
          in: query
          description: Every client's meshes, each with its `owner` (admin keys only).
          schema: {type: boolean, default: false}
      responses:
        '200':
          description: The stored meshes.
          content:
            application/json:
              schema: {$ref: 'schemas/mesh_list.json'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    post:
      tags: [meshes]
      operationId: uploadMesh
      summary: Validate, store and prepare a mesh.
      description: |
        The body is a mesh file in any supported format. The format comes from
        the `format` query parameter, else from Content-Type (`model/obj`,
        `model/stl`, `application/sla`, `application/ply`, `application/off`,
        `application/json`, `x-`/`vnd.` prefixes accepted), else it is sniffed
        from the bytes (`application/octet-stream`, `text/plain`, none).

        A body without faces is a point cloud (a PLY with no face element,
        xyz / pts text, JSON `{"points": [[x, y, z], ...]}`, raw with nf = 0):
        the report says `kind: point_cloud` with its nearest-neighbour
        spacing, sources and distances are its point indices, and it is
        solved on the tufted Laplacian of its local triangulations
        (docs/point-clouds.md).

        The mesh ID is the SHA-256 of the parsed mesh in a canonical binary form
        and the options, so the same mesh with the same options gets the same
        ID in any file format. The mesh is on disk (fsync'd) before the answer.
        **201** means this upload stored and prepared it; **200** means a mesh
        with this ID was already stored (or a concurrent upload of it finished
        first): nothing was prepared again, `created` is false and the report
        is the first upload's.

        Behind a balancer (`--balancer-url`), the receiving replica stores the
        mesh and calls `POST /v1/meshes/{id}/prepare` through the balancer, so
        that the mesh's owner prepares it; the answer comes once that call
        returns (`placement: owner`, `prepared_by` names the owner), for
        already stored meshes too. If the call fails the mesh is prepared
        here (`placement: fallback`); if the owner refuses it (413, 422) the
        mesh is removed again and that error is the answer.

        With `Prefer: respond-async` (RFC 7240; no balancer) the answer is
        **202** as soon as the mesh is read, validated and stored: a malformed
        file is still its 4xx at once. The body is the mesh record
        (`GET /v1/meshes/{id}`) with `state: preparing` (or `ready` when it was
        prepared already), `Location` names it, and `Preference-Applied:
        respond-async` says the preference was honoured. Poll `Location` until
        `state` is `ready` or `failed` (docs/clients.md). The preparation
        counts against the client's `max_concurrent_prepares` until it ends.
      parameters:
        - name: Prefer
          in: header
          description: '`respond-async`: answer 202 once stored and prepare in the background.'
          schema: {type: string, example: respond-async}
        - name: format
          in: query
          schema: {type: string, enum: [off, obj, ply, stl, json, raw, xyz, pts, auto]}
        - name: time_factor
          in: query
          description: >-
            m in t = m h², h the mean edge length. A refined triangulation
            takes h from its own edges, and for an input of under 20k
            vertices t = 0.15 m h² (directions there come from the gradient
            of log u, which makes the smaller t pay).
          schema: {type: number, exclusiveMinimum: 0, default: 1.0}
        - name: boundary
          in: query
          schema: {type: string, enum: [neumann, dirichlet, average], default: average}
        - name: laplacian
          in: query
          description: >-
            The triangulation the operators are built on: the input's own
            (cotan), or its intrinsic Delaunay triangulation (edge flips on
            intrinsic lengths; identical on Delaunay meshes, far more accurate
            on meshes with obtuse triangles), or that triangulation refined
            with intrinsic vertices until no angle is below 25° and no
            circumradius above half the mean edge length, and a mesh of under
            20k vertices to about 20k (intrinsic_delaunay_refined: the most
            accurate against exact distances on the mesh, at about 2-4x the
            vertices, so slower to prepare and query), or auto (the
            default): refined where more than 10% of the flipped faces have
            an angle under 25° (sliver-heavy and very obtuse meshes), else
            intrinsic_delaunay; auto takes tufted (the intrinsic Delaunay
            triangulation of the tufted cover, Sharp & Crane 2020) where an
            edge has three or more faces or two inconsistently oriented ones.
            Results are at the input's vertices in every case.
          schema: {type: string, enum: [auto, cotan, intrinsic_delaunay, intrinsic_delaunay_refined, tufted], default: auto}
      requestBody:
        required: true
        content:
          application/octet-stream:
            schema: {type: string, format: binary}
          model/obj:
            schema: {type: string}
          model/stl:
            schema: {type: string, format: binary}
          application/ply:
            schema: {type: string, format: binary}
          application/off:
            schema: {type: string}
          application/json:
            schema: {type: object}
      responses:
        '201':
          description: Stored and prepared.
          headers:
            Location: {schema: {type: string}, description: '/v1/meshes/{id}'}
          content:
            application/json:
              schema: {$ref: 'schemas/upload_response.json'}
        '200':
          description: Already stored under this ID (created is false).
          headers:
            Location: {schema: {type: string}, description: '/v1/meshes/{id}'}
          content:
            application/json:
              schema: {$ref: 'schemas/upload_response.json'}
        '202':
          description: Stored; being prepared (Prefer respond-async). Poll Location.
          headers:
            Location: {schema: {type: string}, description: '/v1/meshes/{id}'}
            Preference-Applied: {schema: {type: string, enum: [respond-async]}}
          content:
            application/json:
              schema: {$ref: 'schemas/mesh.json'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
        '507': {$ref: '#/components/responses/InsufficientStorage'}
  /v1/meshes/{id}:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    get:
      tags: [meshes]
      operationId: getMesh
      summary: A stored mesh's options, report, cache and preparation state.
      responses:
        '200':
          description: The mesh.
          content:
            application/json:
              schema: {$ref: 'schemas/mesh.json'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
    delete:
      tags: [meshes]
      operationId: deleteMesh
      summary: Remove the caller's mesh.
      description: |
        Drops the caller's reference. The stored mesh and its prepared solver
        are shared by every client that uploaded the same content and go with
        the last reference: another client's mesh is never affected.
      responses:
        '204': {description: Removed.}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '403': {$ref: '#/components/responses/Forbidden'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
  /v1/meshes/{id}/distance:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    post:
      tags: [queries]
      operationId: distance
      summary: Geodesic distance from sources.
      description: |
        A mesh not in memory (evicted, or after a restart) is prepared again
        from disk first; concurrent queries wait for that one preparation.

        With `Accept: application/octet-stream` the body is the distances as
        IEEE-754 float32, little-endian: `X-Heatgeo-Fields` fields (one per
        source set) of `X-Heatgeo-Count` values each, concatenated. Unreachable
        points are +inf (0x7f800000) where JSON has null.
        `X-Heatgeo-Max-Distance` lists each field's largest finite distance,
        comma-separated (`null` when none).

        `"method": "exact"` computes exact polyhedral geodesic distances
        instead of the heat method's (docs/algorithm.md#exact-geodesics-method-exact):
        slower, on one thread, within the server's `--exact-max-vertices`
        (413 above it) and `--exact-timeout-ms` (504 `exact_timeout` past it).
        The default, `"auto"`, computes exactly on a mesh whose prepare-time
        accuracy check (meshes of 1k-10k vertices, the mesh's `accuracy`)
        found the heat method over 0.8% mean or 1.6% max error, and with the
        heat method otherwise; `"heat"` forces the heat method. The response's
        `method.chosen_by` says which of the two chose.
        Every response says which method produced it: `method` in JSON,
        `X-Heatgeo-Method` in binary responses.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: 'schemas/distance_request.json'}
            examples:
              vertices: {value: {sources: [0, 17]}}
              point: {value: {sources: [{face: 3, bary: [0.2, 0.3, 0.5]}], targets: [5, 9]}}
              batch: {value: {source_sets: [[0], [42]]}}
              exact: {value: {sources: [0], method: exact}}
              position: {value: {sources: [{point: [0.1, 0.9, 0.2]}], targets: [{point: [-1.0, 0.0, 0.0]}]}}
      responses:
        '200':
          description: Distances.
          headers:
            X-Heatgeo-Count: {schema: {type: integer}, description: values per field (binary only)}
            X-Heatgeo-Fields: {schema: {type: integer}, description: number of fields (binary only)}
            X-Heatgeo-Max-Distance: {schema: {type: string}, description: 'per field, comma-separated (binary only)'}
            X-Heatgeo-Cache: {schema: {type: string, enum: [hit, miss]}, description: 'whether the solver was in memory (binary only; JSON has cache)'}
            X-Heatgeo-Solve-Ms: {schema: {type: number}, description: 'the solve time in milliseconds (binary only; JSON has timing)'}
            X-Heatgeo-Method: {schema: {type: string}, description: '`heat; laplacian=L; time_step=t` or `exact` (binary only; JSON has method)'}
          content:
            application/json:
              schema: {$ref: 'schemas/distance_response.json'}
            application/octet-stream:
              schema: {type: string, format: binary}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
        '504': {$ref: '#/components/responses/ExactTimeout'}
  /v1/meshes/{id}/path:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    post:
      tags: [queries]
      operationId: path
      summary: Geodesic paths from a source to targets.
      description: |
        For each target, a shortest path on the surface from the source to it
        (docs/algorithm.md#paths): its length and its points from source to
        target, each a face with barycentric weights and its position; every
        two consecutive points lie on one face. One distance query from the
        source serves every target. A target in another component than the
        source gets null. A source equal to the target gives a one-point
        path of length 0. With "method": "exact" the paths are traced on
        exact polyhedral distances instead of the heat method's (the limits
        of exact distance queries apply); the response names the method.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: 'schemas/path_request.json'}
            examples:
              vertices: {value: {source: 0, targets: [17, 42]}}
              point: {value: {source: {face: 3, bary: [0.2, 0.3, 0.5]}, targets: [5]}}
              exact: {value: {source: 0, targets: [17], method: exact}}
      responses:
        '200':
          description: Paths, one per target.
          content:
            application/json:
              schema: {$ref: 'schemas/path_response.json'}
              examples:
                one:
                  value:
                    id: 3f2a9c0e1b4d5a6f7e8d9c0b1a2f3e4d5c6b7a8f9e0d1c2b3a4f5e6d7c8b9a0f
                    count: 1
                    paths:
                      - length: 0.5
                        points:
                          - {face: 0, bary: [1, 0, 0], xyz: [0, 0, 0]}
                          - {face: 0, bary: [0, 1, 0], xyz: [0.5, 0, 0]}
                    method: {name: heat, laplacian: intrinsic_delaunay, time_step: 0.0004, chosen_by: auto}
                    cache: hit
                    timing: {prepare_ms: 0, queue_ms: 0.01, solve_ms: 1.2, trace_ms: 0.3, total_ms: 1.6}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
        '504': {$ref: '#/components/responses/PathTimeout'}
  /v1/meshes/{id}/geometry:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    get:
      tags: [meshes]
      operationId: getGeometry
      summary: The stored mesh's vertices and triangles, for display.
      description: |
        The raw buffer framing of uploads (docs/formats.md, "Raw buffer framing") with
        float32 positions: `HGEO`, then uint32 version 1, position type 1
        (float32), index type 1 (uint32), vertex count nv, face count nf, all
        little-endian; then nv × 3 float32 x y z and nf × 3 uint32 corners.
        The length is exactly 24 + 12·nv + 12·nf bytes. The faces are the
        triangles as stored (polygons of the uploaded file fan-triangulated,
        in file order), so face i is the `face` of surface points in
        `/distance`. The body is itself a valid upload (format `raw`). An ID
        names fixed content, so the response may be cached indefinitely.
      responses:
        '200':
          description: The geometry.
          headers:
            Cache-Control: {schema: {type: string}, description: 'private, max-age=31536000, immutable'}
          content:
            application/octet-stream:
              schema: {type: string, format: binary}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
  /v1/meshes/{id}/prepare:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    post:
      tags: [meshes]
      operationId: prepareMesh
      summary: Prepare a stored mesh on this replica and keep it in memory.
      description: |
        Idempotent: a mesh already prepared here answers at once with
        `cache: hit`; concurrent calls wait for one preparation. No body.
        Uploads call it through the balancer (docs/deployment.md), whose hash
        on the ID in the path delivers it to the mesh's owner; it is never
        forwarded further. 413 when the prepared solver exceeds the whole
        cache budget (it is then not kept). With `--api-keys` it needs a key
        of role `read` or above and resolves the ID in that client's
        namespace, like `/distance`; uploads pass the client's own
        Authorization header on.
      responses:
        '200':
          description: Prepared and held here.
          content:
            application/json:
              schema: {$ref: 'schemas/prepare_response.json'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
  /v1/meshes/{id}/nearest:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    post:
      tags: [queries]
      operationId: nearest
      summary: The closest surface point (on a point cloud, the nearest cloud point) to each point in space.
      description: |
        Exact to round-off (a BVH over the faces, each candidate measured in
        double precision; docs/nearest.md). On a point cloud the answer is
        the nearest cloud point, `{"vertex", "xyz", "distance"}` without face
        or weights (a k-d tree; docs/point-clouds.md). `{"point": [x, y, z]}`
        as a source or target of `/distance` and `/table` snaps to the same
        point. 413 beyond --max-nearest-points points.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: 'schemas/nearest_request.json'}
            examples:
              two: {value: {points: [[0.0, 0.0, 2.0], [0.5, 0.1, 0.0]]}}
      responses:
        '200':
          description: One closest point per query point, in order.
          content:
            application/json:
              schema: {$ref: 'schemas/nearest_response.json'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
  /v1/meshes/{id}/table:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    post:
      tags: [queries]
      operationId: table
      summary: Distances from each source alone to every target.
      description: |
        Solved in chunks of rows through the batched solve and streamed
        (chunked transfer) as they are computed, so a large table needs one
        chunk's memory. 413 beyond --max-table-rows, --max-table-cols or
        --max-table-cells. Errors found before the first rows are sent get
        their status; a failure later (the server stopping) ends the body
        early, which the client sees as a truncated table.

        `"method": "exact"` makes every row an exact run, as on `/distance`:
        one thread, within `--exact-max-vertices` (413 above it), and the
        whole table within `--exact-timeout-ms` (504 `exact_timeout` past
        it). Such a table is computed before the response starts, not
        streamed. The response names its method (`X-Heatgeo-Method` too).

        With `Accept: application/octet-stream` the body is `X-Heatgeo-Rows`
        × `X-Heatgeo-Cols` IEEE-754 float32 values, little-endian, row-major;
        unreachable targets are +inf (0x7f800000) where JSON has null.
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: 'schemas/table_request.json'}
            examples:
              square: {value: {sources: [0, 17, {point: [0.0, 0.0, 2.0]}]}}
              rectangle: {value: {sources: [0, 17], targets: [3, {face: 3, bary: [0.2, 0.3, 0.5]}]}}
              exact: {value: {sources: [0, 17, 40], method: exact}}
      responses:
        '200':
          description: The table.
          headers:
            X-Heatgeo-Rows: {schema: {type: integer}, description: rows (sources)}
            X-Heatgeo-Cols: {schema: {type: integer}, description: columns (targets)}
            X-Heatgeo-Method: {schema: {type: string}, description: '`heat; laplacian=L; time_step=t` or `exact`'}
          content:
            application/json:
              schema: {$ref: 'schemas/table_response.json'}
            application/octet-stream:
              schema: {type: string, format: binary}
        '400': {$ref: '#/components/responses/BadRequest'}
        '401': {$ref: '#/components/responses/Unauthorized'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '429': {$ref: '#/components/responses/TooManyRequests'}
        '500': {$ref: '#/components/responses/ServerError'}
        '503': {$ref: '#/components/responses/Overloaded'}
        '504': {$ref: '#/components/responses/ExactTimeout'}
  /healthz:
    get:
      tags: [operations]
      operationId: healthz
      security: []
      summary: The process is alive.
      responses:
        '200':
          description: Alive.
          content:
            application/json:
              schema: {$ref: 'schemas/status.json'}
  /readyz:
    get:
      tags: [operations]
      operationId: readyz
      security: []
      summary: Ready to serve (index loaded, not shutting down).
      responses:
        '200':
          description: Ready.
          content:
            application/json:
              schema: {$ref: 'schemas/status.json'}
        '503': {$ref: '#/components/responses/Overloaded'}
  /metrics:
    get:
      tags: [operations]
      operationId: metrics
      security: []
      summary: Prometheus text exposition.
      responses:
        '200':
          description: Metrics (labels are route templates, methods and statuses; never mesh IDs).
          content:
            text/plain:
              schema: {type: string}
  /:
    get:
      tags: [viewer]
      operationId: viewer
      summary: The web viewer (static files from --web-root).
      security: []
      description: |
        Any GET or HEAD path that no API route matches is a file under the
        web root (`/` and folders mean `index.html`). Paths with `..`, `.`,
        empty segments, backslashes or NUL, and symlinks leading outside the
        root, name nothing (404). Files carry `ETag` and `Cache-Control:
        no-cache`; `If-None-Match` with the current ETag gets 304. When no
        viewer is installed, `/` is a 404 saying so. No API key is needed
        for these files (the page asks for one when the API answers 401).
      responses:
        '200':
          description: The file, with a Content-Type from its extension.
          headers:
            ETag: {schema: {type: string}}
            Cache-Control: {schema: {type: string}, description: no-cache}
          content:
            text/html:
              schema: {type: string}
        '304': {description: Not modified (If-None-Match matched the ETag).}
        '404': {$ref: '#/components/responses/NotFound'}
  /v1/openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      security: []
      summary: This document.
      responses:
        '200':
          description: OpenAPI 3.1.
          content:
            application/yaml:
              schema: {type: string}
components:
  securitySchemes:
    apiKey:
      type: http
      scheme: bearer
      description: |
        A key from `heatgeo keygen NAME --role read|write|admin` (`hg_` and 43
        URL-safe characters, 256 random bits). The server stores only its
        SHA-256 in the `--api-keys` file and compares in constant time.
  parameters:
    MeshId:
      name: id
      in: path
      required: true
      schema: {$ref: 'schemas/mesh_id.json'}
  responses:
    BadRequest:
      description: Malformed JSON, parameters or mesh file (invalid_input).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    NotFound:
      description: >-
        Unknown mesh or endpoint (not_found). Another client's mesh ID gets
        this same response, byte for byte.
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    TooLarge:
      description: >-
        Body, mesh, source count or prepared size over a limit (too_large); a
        client's storage quota, named in the message: max_meshes,
        max_stored_bytes or max_vertices (quota_exceeded).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    Unsupported:
      description: Unknown mesh format or Content-Encoding (unsupported_format, unsupported_encoding).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    Unprocessable:
      description: Invalid mesh, unfactorable system, or a source or target out of range (invalid_mesh, solver_failure, out_of_range).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    ServerError:
      description: >-
        A stored mesh that fails its checksum (stored_mesh_corrupt: delete it
        and upload it again), or another server fault (internal, io_error).
        The message is generic; the server logs the detail once with the
        request ID.
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    InsufficientStorage:
      description: >-
        The data directory's file system is full (insufficient_storage).
        Nothing of the upload was stored; retry once there is space.
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    ExactTimeout:
      description: >-
        An exact query ran past the server's --exact-timeout-ms
        (exact_timeout). Retrying the same query does not help: use the heat
        method or a smaller mesh.
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    PathTimeout:
      description: >-
        Tracing the paths ran past the server's --request-timeout
        (deadline_exceeded: send fewer targets at a time), or, with "method":
        "exact", the exact distances ran past --exact-timeout-ms
        (exact_timeout). Retrying the same request does not help.
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    Overloaded:
      description: No capacity within the request deadline, the mesh's preparation not finished by then (mesh_preparing), or shutting down (overloaded, unavailable). Retry-After says when to retry.
      headers:
        Retry-After: {schema: {type: integer}}
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    Unauthorized:
      description: No API key, or not a valid one (unauthorized).
      headers:
        WWW-Authenticate:
          schema: {type: string}
          description: '`Bearer realm="heatgeo"`, with `error="invalid_token"` for a wrong key.'
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    Forbidden:
      description: The key's role does not allow this operation (forbidden).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    TooManyRequests:
      description: >-
        Over the client's request rate (rate_limited: requests_per_second) or
        its concurrent uploads or queries (concurrency_limit:
        max_concurrent_prepares, max_inflight_queries); the message names the
        limit. Retry-After says when to retry.
      headers:
        Retry-After: {schema: {type: integer}}
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
