// heatgeo's JavaScript client: one ES module, no dependencies. Works in
// browsers and in Node 18+ (built-in fetch). Distances travel as float32
// (Accept: application/octet-stream) and come back as Float32Array, with
// +Infinity where no source reaches; the HTTP API is proto/openapi.yaml.
//
//   import { Client } from './heatgeo.js';
//   const client = new Client('http://127.0.0.1:8080');
//   const mesh = await client.upload(bytes, { format: 'off' });
//   const d = await client.distance(mesh.id, [0]);   // Float32Array, one per vertex

// How often a 429 or 503 is retried, and the longest Retry-After honoured
// (seconds): past that a caller is better told of the overload.
const DEFAULT_RETRIES = 3;
const DEFAULT_MAX_RETRY_WAIT = 30;
const KNOWN_FORMATS = ['off', 'obj', 'ply', 'stl', 'json', 'raw'];
// Files at least this large are uploaded with Prefer: respond-async and then
// polled until prepared (about 300k vertices in binary PLY), so no
// connection sits idle through a preparation longer than a proxy allows.
export const ASYNC_UPLOAD_BYTES = 16 << 20;
// waitUntilReady's polling (seconds): the first interval, growing by half
// each time up to the longest.
const DEFAULT_POLL = 0.2;
const MAX_POLL = 5;

/**
 * An error answered by the server, or code 'unreachable' (status 0) when no
 * HTTP response arrived at all.
 */
export class ApiError extends Error {
  /**
   * @param {number} status HTTP status, 0 when there was no response
   * @param {string} code the server's stable error code
   * @param {string} message the server's message
   * @param {{requestId?: string|null, retryAfter?: number|null}} [extra]
   */
  constructor(status, code, message, { requestId = null, retryAfter = null } = {}) {
    super(message);
    this.name = 'ApiError';
    this.status = status;
    this.code = code;
    this.requestId = requestId;
    this.retryAfter = retryAfter;
  }
}

/** waitUntilReady's timeout passed with the mesh still preparing. */
export class TimeoutError extends Error {
  constructor(message) {
    super(message);
    this.name = 'TimeoutError';
  }
}

/**
 * @typedef {number | {face: number, bary: number[]}} Source
 *   a vertex index, or a surface point: a face and barycentric weights on its corners
 * @typedef {{id: string, vertices: number, faces: number, created?: boolean,
 *            state?: 'ready'|'preparing'|'failed', phase?: string, progress?: number,
 *            [key: string]: any}} MeshRecord
 * @typedef {{field: Float32Array, max: number|null, solveMs: number}} DistanceField
 */

const sleep = (seconds) => new Promise((resolve) => setTimeout(resolve, seconds * 1000));

function retryAfterOf(headers) {
  const v = headers.get('Retry-After');
  if (v === null) return null;
  const n = Number(v);
  return Number.isFinite(n) ? n : null;
}

async function errorFrom(response) {
  let code = 'http_' + response.status;
  let message = response.statusText || 'HTTP ' + response.status;
  try {
    const body = await response.json();
    if (body && body.error) ({ code, message } = body.error);
  } catch {
    // not the server's JSON error body (a proxy's page, say): keep the status line
  }
  return new ApiError(response.status, code, message, {
    requestId: response.headers.get('X-Request-Id'),
    retryAfter: retryAfterOf(response.headers),
  });
}

function formatOf(body, format) {
  if (format) return format;
  const name = typeof body?.name === 'string' ? body.name : '';
  const ext = (name.match(/\.([a-z0-9]+)$/i) || [])[1]?.toLowerCase();
  return KNOWN_FORMATS.includes(ext) ? ext : null;  // null: the server sniffs
}

function floats(buffer, count, fields) {
  if (buffer.byteLength !== 4 * count * fields) {
    throw new ApiError(200, 'invalid_response',
      `expected ${count * fields} distances, got ${buffer.byteLength / 4}`);
  }
  const all = new Float32Array(buffer);
  return Array.from({ length: fields }, (_, k) => all.subarray(k * count, (k + 1) * count));
}

export class Client {
  /**
   * @param {string} [baseUrl] the server, e.g. 'http://127.0.0.1:8080'; '' (a
   *   browser page served by heatgeo): paths relative to the page
   * @param {{apiKey?: string|null, retries?: number, maxRetryWait?: number,
   *          asyncUploadBytes?: number, fetch?: typeof fetch}} [options]
   *   asyncUploadBytes: the size from which upload() goes asynchronously
   */
  constructor(baseUrl = '', { apiKey = null, retries = DEFAULT_RETRIES,
    maxRetryWait = DEFAULT_MAX_RETRY_WAIT, asyncUploadBytes = ASYNC_UPLOAD_BYTES,
    fetch: fetchImpl = undefined } = {}) {
    this.asyncUploadBytes = asyncUploadBytes;
    this.base = baseUrl ? baseUrl.replace(/\/?$/, '/') : '';
    this.apiKey = apiKey;
    this.retries = Math.max(0, retries);
    this.maxRetryWait = maxRetryWait;
    this.fetchImpl = fetchImpl ?? ((...args) => globalThis.fetch(...args));
  }

  // ---------------------------------------------------------------- meshes

  /**
   * Stores and prepares a mesh file. The same mesh with the same options gets
   * the same ID in any format (created: false the second time).
   *
   * wait (default true) resolves once the mesh is prepared; a file of
   * asyncUploadBytes (16 MiB by default) or more then goes with Prefer: respond-async
   * and is polled (waitUntilReady, with `timeout`). wait: false always
   * uploads asynchronously and resolves once the mesh is stored (state
   * 'preparing', usually).
   * @param {Blob|ArrayBuffer|Uint8Array|string} body the file's bytes (a File's
   *   name gives the format when `format` is not set)
   * @param {{format?: string, time_factor?: number, boundary?: string, laplacian?: string,
   *          wait?: boolean, timeout?: number|null,
   *          onProgress?: (sent: number, total: number) => void, onSent?: () => void,
   *          signal?: AbortSignal}} [options] onProgress and onSent (upload
   *   progress) need a browser's XMLHttpRequest; elsewhere they are not called
   * @returns {Promise<MeshRecord>}
   */
  async upload(body, { format, onProgress, onSent, signal, wait = true, timeout = null, ...options } = {}) {
    const size = body?.size ?? body?.byteLength ?? body?.length ?? 0;
    const asynchronous = !wait || size >= this.asyncUploadBytes;
    const record = await this.#upload(body, { format, onProgress, onSent, signal, asynchronous, options });
    if (!(asynchronous && wait) || (record?.state ?? 'ready') === 'ready') return record;
    const ready = await this.waitUntilReady(record.id, { timeout, signal });
    return { ...ready, created: record.created };
  }

  /**
   * Polls the mesh's record until its preparation ends; resolves with the
   * record once 'ready'. The interval starts at `poll` seconds and grows by
   * half each time, up to 5 s. Rejects with ApiError (the failure's status
   * and code) when it 'failed', with TimeoutError once `timeout` seconds
   * pass first (null: no limit).
   * @param {{timeout?: number|null, poll?: number, signal?: AbortSignal}} [options]
   * @returns {Promise<MeshRecord>}
   */
  async waitUntilReady(id, { timeout = null, poll = DEFAULT_POLL, signal } = {}) {
    const deadline = timeout === null ? null : Date.now() + timeout * 1000;
    let interval = Math.max(poll, 0.01);
    for (;;) {
      const record = await (await this.#call(`v1/meshes/${encodeURIComponent(id)}`, { signal })).json();
      const state = record.state ?? 'ready';
      if (state === 'failed') {
        throw new ApiError(record.error_status ?? 0, record.error?.code ?? 'failed',
          record.error?.message ?? 'the preparation failed');
      }
      if (state !== 'preparing') return record;
      if (deadline !== null) {
        const left = (deadline - Date.now()) / 1000;
        if (left <= 0) {
          throw new TimeoutError(`mesh ${id} still preparing after ${timeout} s ` +
            `(${record.phase}, ${Math.round(100 * (record.progress ?? 0))}%)`);
        }
        interval = Math.min(interval, left);
      }
      await sleep(interval);
      interval = Math.min(interval * 1.5, MAX_POLL);
    }
  }

  async #upload(body, { format, onProgress, onSent, signal, asynchronous, options }) {
    const query = new URLSearchParams();
    const fmt = formatOf(body, format);
    if (fmt) query.set('format', fmt);
    for (const [k, v] of Object.entries(options)) if (v !== undefined && v !== null) query.set(k, String(v));
    const qs = query.toString();
    const path = 'v1/meshes' + (qs ? '?' + qs : '');
    const headers = { 'Content-Type': 'application/octet-stream' };
    if (asynchronous) headers.Prefer = 'respond-async';
    if ((onProgress || onSent) && typeof XMLHttpRequest !== 'undefined') {
      return this.#uploadWithProgress(path, body, headers, onProgress, onSent);
    }
    const response = await this.#call(path, { method: 'POST', body, signal, headers });
    return response.json();
  }

  /** @returns {Promise<MeshRecord[]>} the caller's stored meshes */
  async meshes() {
    return (await (await this.#call('v1/meshes')).json()).meshes;
  }

  /** @returns {Promise<MeshRecord>} one stored mesh's record */
  async mesh(id) {
    return (await this.#call(`v1/meshes/${encodeURIComponent(id)}`)).json();
  }

  /** Removes a mesh from the server's disk and memory. */
  async delete(id) {
    await this.#call(`v1/meshes/${encodeURIComponent(id)}`, { method: 'DELETE' });
  }

  /** Prepares a stored mesh on the server that answers (idempotent). */
  async prepare(id) {
    return (await this.#call(`v1/meshes/${encodeURIComponent(id)}/prepare`, { method: 'POST' })).json();
  }

  /**
   * The stored mesh as typed arrays, in the server's face order: face i of
   * `indices` is what a surface point's `face` names.
   * @returns {Promise<{positions: Float32Array, indices: Uint32Array}>}
   */
  async geometry(id) {
    const response = await this.#call(`v1/meshes/${encodeURIComponent(id)}/geometry`);
    const buffer = await response.arrayBuffer();
    const view = new DataView(buffer);
    const magic = String.fromCharCode(...new Uint8Array(buffer, 0, Math.min(4, buffer.byteLength)));
    if (buffer.byteLength < 24 || magic !== 'HGEO' || view.getUint32(8, true) !== 1) {
      throw new ApiError(200, 'invalid_response', 'the geometry response is not a float32 HGEO buffer');
    }
    const nv = view.getUint32(16, true);
    const nf = view.getUint32(20, true);
    if (buffer.byteLength !== 24 + 12 * nv + 12 * nf) {
      throw new ApiError(200, 'invalid_response', 'the geometry response has the wrong length');
    }
    return {
      positions: new Float32Array(buffer, 24, 3 * nv),
      indices: new Uint32Array(buffer, 24 + 12 * nv, 3 * nf),
    };
  }

  // ---------------------------------------------------------------- queries

  /**
   * Geodesic distance from the nearest source to every vertex (vertex order)
   * or to each target; Infinity where no source reaches.
   * @param {Source[]} sources
   * @param {{targets?: Source[], binary?: boolean, method?: 'auto'|'heat'|'exact', signal?: AbortSignal}} [options]
   *   binary (default true): float32 transfer, a Float32Array; false: JSON, an
   *   Array of numbers in double precision. method: 'auto' (the server's
   *   default: exact where the mesh's accuracy check found the heat method
   *   over its bounds), 'heat' or 'exact' (exact polyhedral geodesics:
   *   slower, within the server's exact limits)
   * @returns {Promise<Float32Array|number[]>}
   */
  async distance(id, sources, { targets, binary = true, method, signal } = {}) {
    const payload = { sources, ...(targets ? { targets } : {}), ...(method ? { method } : {}) };
    return (await this.#distances(id, payload, binary, signal)).fields[0];
  }

  /**
   * One field per source set, in one batched solve.
   * @param {Source[][]} sourceSets
   * @param {{targets?: Source[], binary?: boolean, method?: 'auto'|'heat'|'exact', signal?: AbortSignal}} [options]
   * @returns {Promise<Array<Float32Array|number[]>>}
   */
  async distanceBatch(id, sourceSets, { targets, binary = true, method, signal } = {}) {
    const payload = {
      source_sets: sourceSets, ...(targets ? { targets } : {}), ...(method ? { method } : {}),
    };
    return (await this.#distances(id, payload, binary, signal)).fields;
  }

  /**
   * distance() in float32 with what the server says of it: the largest
   * finite distance and the solve's time.
   * @returns {Promise<DistanceField>}
   */
  async distanceField(id, sources, { targets, signal } = {}) {
    const payload = { sources, ...(targets ? { targets } : {}) };
    const r = await this.#distances(id, payload, true, signal);
    return { field: r.fields[0], max: r.max[0], solveMs: r.solveMs };
  }

  /**
   * A geodesic path on the surface from `source` to each target (one distance
   * query serves them all): {length, points: [{face, bary, xyz}, ...]} from
   * source to target, or null where no path reaches (another component).
   * @param {Source} source
   * @param {Source[]} targets
   * @param {{method?: 'auto'|'heat'|'exact', signal?: AbortSignal}} [options] method
   *   'exact' traces the paths on exact distances (slower; the server bounds it).
   * @returns {Promise<Array<{length: number, points: Array<{face: number, bary: number[], xyz: number[]}>}|null>>}
   */
  async path(id, source, targets, { method, signal } = {}) {
    const response = await this.#call(`v1/meshes/${encodeURIComponent(id)}/path`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ source, targets, ...(method ? { method } : {}) }),
      signal,
    });
    return (await response.json()).paths;
  }

  async #distances(id, payload, binary, signal) {
    const headers = { 'Content-Type': 'application/json' };
    if (binary) headers.Accept = 'application/octet-stream';
    const response = await this.#call(`v1/meshes/${encodeURIComponent(id)}/distance`, {
      method: 'POST', headers, body: JSON.stringify(payload), signal,
    });
    const solveMs = Number(response.headers.get('X-Heatgeo-Solve-Ms'));
    if (!binary) {
      const j = await response.json();
      const list = j.fields ?? [{ distances: j.distances, max_distance: j.max_distance }];
      return {
        fields: list.map((f) => f.distances.map((x) => (x === null ? Infinity : x))),
        max: list.map((f) => f.max_distance),
        solveMs: j.timing?.solve_ms ?? solveMs,
      };
    }
    const count = Number(response.headers.get('X-Heatgeo-Count'));
    const nfields = Number(response.headers.get('X-Heatgeo-Fields') ?? 1);
    const max = (response.headers.get('X-Heatgeo-Max-Distance') ?? '')
      .split(',').map((s) => (s === 'null' || s === '' ? null : Number(s)));
    return { fields: floats(await response.arrayBuffer(), count, nfields), max, solveMs };
  }

  /**
   * The closest surface point to each of `points` ([x, y, z] each); on a
   * point cloud the nearest cloud point, `{vertex, xyz, distance}`.
   * @param {string} id
   * @param {number[][]} points
   * @returns {Promise<Array<{face?: number, bary?: number[], vertex?: number, xyz: number[], distance: number}>>}
   */
  async nearest(id, points, { signal } = {}) {
    const response = await this.#call(`v1/meshes/${encodeURIComponent(id)}/nearest`, {
      method: 'POST', headers: { 'Content-Type': 'application/json' },
      body: JSON.stringify({ points }), signal,
    });
    return (await response.json()).points;
  }

  /**
   * Row i: the distances from sources[i] alone to every target (targets
   * default to the sources); Infinity where unreachable. A source or target
   * may also be {point: [x, y, z]}, snapped to the closest surface point.
   * @param {string} id
   * @param {Source[]} sources
   * @param {{targets?: Source[], binary?: boolean, method?: 'auto'|'heat'|'exact', signal?: AbortSignal}} [options]
   *   binary (default true): float32 transfer, one Float32Array row-major;
   *   false: JSON, an array of rows. method: as for distance(), each row an
   *   exact run with 'exact'.
   * @returns {Promise<{rows: number, cols: number, distances: Float32Array|number[][]}>}
   */
  async table(id, sources, { targets, binary = true, method, signal } = {}) {
    const headers = { 'Content-Type': 'application/json' };
    if (binary) headers.Accept = 'application/octet-stream';
    const payload = { sources, ...(targets ? { targets } : {}), ...(method ? { method } : {}) };
    const response = await this.#call(`v1/meshes/${encodeURIComponent(id)}/table`, {
      method: 'POST', headers, body: JSON.stringify(payload), signal,
    });
    const rows = Number(response.headers.get('X-Heatgeo-Rows'));
    const cols = Number(response.headers.get('X-Heatgeo-Cols'));
    if (!binary) {
      const j = await response.json();
      const distances = j.distances.map((row) => row.map((x) => (x === null ? Infinity : x)));
      return { rows, cols, distances };
    }
    const buffer = await response.arrayBuffer();
    if (buffer.byteLength !== 4 * rows * cols) {
      throw new ApiError(response.status, 'bad_response',
        `expected ${rows * cols} distances, got ${buffer.byteLength / 4}`);
    }
    return { rows, cols, distances: new Float32Array(buffer) };
  }

  // ---------------------------------------------------------------- operations

  /** Whether /healthz answers 200. */
  async healthy() {
    return this.#probe('healthz');
  }

  /** Whether /readyz answers 200 (ready to serve). */
  async ready() {
    return this.#probe('readyz');
  }

  async #probe(path) {
    try {
      return (await this.fetchImpl(this.base + path)).ok;
    } catch {
      return false;
    }
  }

  // ---------------------------------------------------------------- transport

  #headers(headers = {}) {
    return this.apiKey ? { ...headers, Authorization: `Bearer ${this.apiKey}` } : headers;
  }

  // One request; 429 and 503 retried as Retry-After says, a bounded number
  // of times; any other status of 400 and above is an ApiError.
  async #call(path, init = {}) {
    for (let attempt = 0; ; attempt++) {
      let response;
      try {
        response = await this.fetchImpl(this.base + path, { ...init, headers: this.#headers(init.headers) });
      } catch (e) {
        if (e.name === 'AbortError') throw e;
        throw new ApiError(0, 'unreachable', 'no response from the server');
      }
      if (response.ok) return response;
      const error = await errorFrom(response);
      if (![429, 503].includes(response.status) || attempt >= this.retries) throw error;
      await sleep(Math.min(Math.max(error.retryAfter ?? 1, 0), this.maxRetryWait));
    }
  }

  // XMLHttpRequest rather than fetch: only it reports upload progress.
  // onProgress(sent, total) while the body goes out, then onSent() once it is
  // all sent and the server is validating and preparing.
  #uploadWithProgress(path, body, headers, onProgress, onSent) {
    return new Promise((resolve, reject) => {
      const xhr = new XMLHttpRequest();
      xhr.open('POST', this.base + path);
      xhr.responseType = 'text';
      for (const [name, value] of Object.entries(headers)) xhr.setRequestHeader(name, value);
      if (this.apiKey) xhr.setRequestHeader('Authorization', `Bearer ${this.apiKey}`);
      const size = body?.size ?? body?.byteLength ?? 0;
      xhr.upload.onprogress = (e) => onProgress?.(e.loaded, e.lengthComputable ? e.total : size);
      xhr.upload.onload = () => onSent?.();
      xhr.onerror = () => reject(new ApiError(0, 'unreachable', 'the upload was cut off'));
      xhr.onload = () => {
        let parsed = null;
        try {
          parsed = JSON.parse(xhr.responseText);
        } catch {
          // handled below
        }
        if (xhr.status >= 200 && xhr.status <= 202) return resolve(parsed);
        const e = parsed?.error;
        const retry = Number(xhr.getResponseHeader('Retry-After'));
        reject(new ApiError(xhr.status, e?.code ?? 'http_' + xhr.status, e?.message ?? xhr.statusText, {
          requestId: xhr.getResponseHeader('X-Request-Id'),
          retryAfter: Number.isFinite(retry) && xhr.getResponseHeader('Retry-After') !== null ? retry : null,
        }));
      };
      xhr.send(body);
    });
  }
}
