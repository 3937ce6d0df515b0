// The viewer's calls to the heatgeo HTTP API, through the JavaScript client
// (clients/js/heatgeo.js, copied beside this file by build.mjs). Paths are
// relative to the page, so the viewer works under any prefix a proxy gives it.
import { ApiError, Client } from './heatgeo.js';

export { ApiError };

// The API key, when the server runs with --api-keys: sent as
// "Authorization: Bearer KEY" on every call. Kept in sessionStorage (this tab
// only, gone when it closes) rather than localStorage.
const client = new Client('', { apiKey: sessionStorage.getItem('heatgeo.apiKey') || null });
export function setApiKey(key) {
  client.apiKey = key.trim() || null;
  if (client.apiKey) sessionStorage.setItem('heatgeo.apiKey', client.apiKey);
  else sessionStorage.removeItem('heatgeo.apiKey');
}
export const hasApiKey = () => Boolean(client.apiKey);

export async function listMeshes() {
  return { meshes: await client.meshes() };
}

export const getMesh = (id) => client.mesh(id);

// Uploads a mesh file: onProgress(sent, total) while the body goes out, then
// onSent() once it is all sent and the server is validating and preparing.
export const uploadMesh = (file, { onProgress, onSent } = {}) =>
  client.upload(file, { onProgress, onSent });

// The stored mesh as typed arrays; face i of `indices` is the server's face
// i, so a ray hit's triangle index is what /distance takes as "face".
export const getGeometry = (id) => client.geometry(id);

// Distances from surface points [{face, bary: [b0, b1, b2]}, ...] to every
// vertex as a Float32Array (+Infinity: unreachable), with the largest finite
// distance and the server's solve time.
export const distanceField = (id, sources, signal) => client.distanceField(id, sources, { signal });

// Geodesic paths from one surface point to others: [{length, points: [{face,
// bary, xyz}, ...]} or null (unreachable), ...], one per target.
export const paths = (id, source, targets, signal) => client.path(id, source, targets, { signal });
