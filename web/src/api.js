// Calling the heatgeo HTTP API from a browser: everything the viewer sends
// goes through these functions (see proto/openapi.yaml for the contract).

// An API error with the server's stable code and message (or code
// 'unreachable' when no HTTP response arrived at all).
export class ApiError extends Error {
  constructor(status, code, message) {
    super(message);
    this.status = status;
    this.code = code;
  }
}

// The API key, when the server runs with --api-keys: sent as
// "Authorization: Bearer KEY" on every call. Kept in sessionStorage (this tab
// only, gone when it closes) rather than localStorage.
let apiKey = sessionStorage.getItem('heatgeo.apiKey') || '';
export function setApiKey(key) {
  apiKey = key.trim();
  if (apiKey) sessionStorage.setItem('heatgeo.apiKey', apiKey);
  else sessionStorage.removeItem('heatgeo.apiKey');
}
export const hasApiKey = () => apiKey !== '';
function withKey(headers = {}) {
  return apiKey ? { ...headers, Authorization: `Bearer ${apiKey}` } : headers;
}

async function errorFrom(response) {
  let code = 'http_' + response.status;
  let message = response.statusText || 'HTTP ' + response.status;
  try {
    const body = await response.json();
    if (body && body.error) ({ code, message } = body.error);
  } catch {
    // not our JSON error body (a proxy's page, say): keep the status line
  }
  return new ApiError(response.status, code, message);
}

async function call(path, init = {}) {
  let response;
  try {
    response = await fetch(path, { ...init, headers: withKey(init.headers) });
  } catch (e) {
    if (e.name === 'AbortError') throw e;
    throw new ApiError(0, 'unreachable', 'no response from the server');
  }
  if (!response.ok) throw await errorFrom(response);
  return response;
}

export async function listMeshes() {
  return (await call('v1/meshes')).json();
}

export async function getMesh(id) {
  return (await call(`v1/meshes/${id}`)).json();
}

// Uploads a mesh file. XMLHttpRequest rather than fetch: only it reports
// upload progress. onProgress(sent, total) while the body goes out, then
// onSent() once it is all sent and the server is validating and preparing.
export function uploadMesh(file, { onProgress, onSent } = {}) {
  return new Promise((resolve, reject) => {
    const ext = (file.name.match(/\.([a-z0-9]+)$/i) || [])[1]?.toLowerCase();
    const known = ['off', 'obj', 'ply', 'stl', 'json', 'raw'];
    const query = known.includes(ext) ? `?format=${ext}` : '';  // else the server sniffs
    const xhr = new XMLHttpRequest();
    xhr.open('POST', 'v1/meshes' + query);
    xhr.responseType = 'text';
    if (apiKey) xhr.setRequestHeader('Authorization', `Bearer ${apiKey}`);
    xhr.upload.onprogress = (e) => onProgress?.(e.loaded, e.lengthComputable ? e.total : file.size);
    xhr.upload.onload = () => onSent?.();
    xhr.onerror = () => reject(new ApiError(0, 'unreachable', 'the upload was cut off'));
    xhr.onload = () => {
      let body = null;
      try {
        body = JSON.parse(xhr.responseText);
      } catch {
        // handled below
      }
      if (xhr.status === 200 || xhr.status === 201) return resolve(body);
      const e = body?.error;
      reject(new ApiError(xhr.status, e?.code ?? 'http_' + xhr.status, e?.message ?? xhr.statusText));
    };
    xhr.send(file);
  });
}

// The stored mesh as typed arrays: the raw framing (docs/formats.md,
// "Raw buffer framing") with float32 positions. Face i of `indices` is the server's face
// i, so a ray hit's triangle index is what /distance takes as "face".
export async function getGeometry(id) {
  const buffer = await (await call(`v1/meshes/${id}/geometry`)).arrayBuffer();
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

// Distances from surface points [{face, bary: [b0, b1, b2]}, ...] to every
// vertex, as float32 (Accept: application/octet-stream): 4 bytes a vertex
// and no parsing, against ~20 bytes of JSON text; unreachable is +Infinity.
export async function distanceField(id, sources, signal) {
  const response = await call(`v1/meshes/${id}/distance`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json', Accept: 'application/octet-stream' },
    body: JSON.stringify({ sources }),
    signal,
  });
  const count = Number(response.headers.get('X-Heatgeo-Count'));
  const field = new Float32Array(await response.arrayBuffer());
  if (field.length !== count) {
    throw new ApiError(200, 'invalid_response', `expected ${count} distances, got ${field.length}`);
  }
  return {
    field,
    max: Number(response.headers.get('X-Heatgeo-Max-Distance')),
    solveMs: Number(response.headers.get('X-Heatgeo-Solve-Ms')),
  };
}
