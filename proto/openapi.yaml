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
    limits apply to the decoded size.
  license:
    name: MIT
jsonSchemaDialect: https://json-schema.org/draft/2020-12/schema
servers:
  - url: http://127.0.0.1:8080
tags:
  - name: meshes
  - name: queries
  - name: operations
paths:
  /v1/meshes:
    get:
      tags: [meshes]
      operationId: listMeshes
      summary: Every stored mesh and its cache state.
      responses:
        '200':
          description: The stored meshes.
          content:
            application/json:
              schema: {$ref: 'schemas/mesh_list.json'}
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

        The mesh ID is the SHA-256 of the parsed mesh in a canonical binary form
        and the options, so the same mesh with the same options gets the same
        ID in any file format. The mesh is on disk (fsync'd) before the answer.
        **201** means this upload stored and prepared it; **200** means a mesh
        with this ID was already stored (or a concurrent upload of it finished
        first): nothing was prepared again, `created` is false and the report
        is the first upload's.
      parameters:
        - name: format
          in: query
          schema: {type: string, enum: [off, obj, ply, stl, json, raw, auto]}
        - name: time_factor
          in: query
          description: m in t = m h², h the mean edge length.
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
            on meshes with obtuse triangles). Results are at the input's
            vertices either way.
          schema: {type: string, enum: [cotan, intrinsic_delaunay], default: intrinsic_delaunay}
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
          content:
            application/json:
              schema: {$ref: 'schemas/upload_response.json'}
        '400': {$ref: '#/components/responses/BadRequest'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '503': {$ref: '#/components/responses/Overloaded'}
  /v1/meshes/{id}:
    parameters:
      - $ref: '#/components/parameters/MeshId'
    get:
      tags: [meshes]
      operationId: getMesh
      summary: A stored mesh's options, report and cache state.
      responses:
        '200':
          description: The mesh.
          content:
            application/json:
              schema: {$ref: 'schemas/mesh.json'}
        '404': {$ref: '#/components/responses/NotFound'}
    delete:
      tags: [meshes]
      operationId: deleteMesh
      summary: Remove a mesh from disk and memory.
      responses:
        '204': {description: Removed.}
        '404': {$ref: '#/components/responses/NotFound'}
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
      requestBody:
        required: true
        content:
          application/json:
            schema: {$ref: 'schemas/distance_request.json'}
            examples:
              vertices: {value: {sources: [0, 17]}}
              point: {value: {sources: [{face: 3, bary: [0.2, 0.3, 0.5]}], targets: [5, 9]}}
              batch: {value: {source_sets: [[0], [42]]}}
      responses:
        '200':
          description: Distances.
          headers:
            X-Heatgeo-Count: {schema: {type: integer}, description: values per field (binary only)}
            X-Heatgeo-Fields: {schema: {type: integer}, description: number of fields (binary only)}
            X-Heatgeo-Max-Distance: {schema: {type: string}, description: per field, comma-separated (binary only)}
          content:
            application/json:
              schema: {$ref: 'schemas/distance_response.json'}
            application/octet-stream:
              schema: {type: string, format: binary}
        '400': {$ref: '#/components/responses/BadRequest'}
        '404': {$ref: '#/components/responses/NotFound'}
        '413': {$ref: '#/components/responses/TooLarge'}
        '415': {$ref: '#/components/responses/Unsupported'}
        '422': {$ref: '#/components/responses/Unprocessable'}
        '503': {$ref: '#/components/responses/Overloaded'}
  /healthz:
    get:
      tags: [operations]
      operationId: healthz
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
      summary: Prometheus text exposition.
      responses:
        '200':
          description: Metrics (labels are route templates, methods and statuses; never mesh IDs).
          content:
            text/plain:
              schema: {type: string}
  /v1/openapi.yaml:
    get:
      tags: [operations]
      operationId: openapi
      summary: This document.
      responses:
        '200':
          description: OpenAPI 3.1.
          content:
            application/yaml:
              schema: {type: string}
components:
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
      description: Unknown mesh or endpoint (not_found).
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
    TooLarge:
      description: Body, mesh, source count or prepared size over a limit (too_large).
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
    Overloaded:
      description: No capacity within the request deadline, or shutting down (overloaded, unavailable). Retry-After says when to retry.
      headers:
        Retry-After: {schema: {type: integer}}
      content:
        application/json:
          schema: {$ref: 'schemas/error.json'}
