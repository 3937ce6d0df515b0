// Compiled (never run) by check.mjs: the types generated from
// proto/openapi.yaml by openapi-typescript must flow into the types the
// JavaScript client and the viewer's API module declare, and what they send
// must be what the contract accepts. A field renamed or retyped on either
// side fails this compile. check.mjs lays the files out as the built viewer
// has them: openapi.d.ts (generated), heatgeo.js and api.js side by side.
import type { components, operations } from './openapi.js';
import { ApiError, Client } from './heatgeo.js';
import * as viewer from './api.js';

type Schemas = components['schemas'];
type Json<Op extends keyof operations, Status extends keyof operations[Op]['responses']> =
  operations[Op]['responses'][Status] extends { content: { 'application/json': infer T } } ? T : never;
type Returns<F extends (...args: any) => any> = Awaited<ReturnType<F>>;

declare const answer: {
  mesh: Json<'getMesh', 200>;
  uploaded: Json<'uploadMesh', 201>;
  again: Json<'uploadMesh', 200>;
  accepted: Json<'uploadMesh', 202>;
  list: Json<'listMeshes', 200>;
  prepared: Json<'prepareMesh', 200>;
  error: Schemas['error'];
};

// Responses, as the clients return them.
export const mesh: Returns<Client['mesh']> = answer.mesh;
export const uploaded: Returns<Client['upload']> = answer.uploaded;
export const again: Returns<Client['upload']> = answer.again;
export const accepted: Returns<Client['upload']> = answer.accepted;
export const ready: Returns<Client['waitUntilReady']> = answer.mesh;
export const acceptedState: 'ready' | 'preparing' | 'failed' | undefined = answer.accepted.state;
export const listed: Returns<Client['meshes']> = answer.list.meshes;
export const viewerList: Returns<typeof viewer.listMeshes> = answer.list;
export const viewerMesh: Returns<typeof viewer.getMesh> = answer.mesh;
export const viewerUpload: Returns<typeof viewer.uploadMesh> = answer.uploaded;
export const errorFields: Pick<ApiError, 'code' | 'message'> = answer.error.error;

// Requests, as the clients build them.
type ClientSource = Parameters<Client['distance']>[1][number];
type ViewerSource = Parameters<typeof viewer.distanceField>[1][number];
declare const sent: { client: ClientSource; viewer: ViewerSource; sets: ClientSource[][] };
export const source: Schemas['source'] = sent.client;
export const viewerSource: Schemas['source'] = sent.viewer;
export const request: Schemas['distance_request'] = { sources: [sent.client], targets: [sent.client] };
export const batch: Schemas['distance_request'] = { source_sets: sent.sets };
