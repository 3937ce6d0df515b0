// The JavaScript client (clients/js/heatgeo.js) in Node against the real
// heatgeo-server: uploads, float32 and JSON distances, batches, errors as
// ApiError, and the bounded retries of 429/503 against a scripted stand-in.
// Run: HEATGEO_SERVER_BIN=... node --test tests/clients/test_js_client.mjs
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdtempSync, rmSync } from 'node:fs';
import { createServer } from 'node:http';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { after, before, describe, test } from 'node:test';

import { ApiError, Client, TimeoutError } from '../../clients/js/heatgeo.js';

const SERVER_BIN = process.env.HEATGEO_SERVER_BIN;

// An icosphere of `level` subdivisions on the unit sphere, as OFF text.
function icosphere(level) {
  const t = (1 + Math.sqrt(5)) / 2;
  const verts = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
    [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  let faces = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
    [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
    [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  for (let l = 0; l < level; l++) {
    const cache = new Map();
    const mid = (a, b) => {
      const key = Math.min(a, b) + ',' + Math.max(a, b);
      if (!cache.has(key)) {
        verts.push(verts[a].map((x, k) => (x + verts[b][k]) / 2));
        cache.set(key, verts.length - 1);
      }
      return cache.get(key);
    };
    faces = faces.flatMap(([a, b, c]) => {
      const ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]];
    });
  }
  const unit = verts.map((v) => v.map((x) => x / Math.hypot(...v)));
  return { verts: unit, faces };
}

function toOff({ verts, faces }) {
  return ['OFF', `${verts.length} ${faces.length} 0`, ...verts.map((v) => v.join(' ')),
    ...faces.map((f) => '3 ' + f.join(' ')), ''].join('\n');
}

// Two separate 4 x 4 grids: no path between them.
function twoGrids() {
  const verts = [], faces = [];
  for (const dx of [0, 5]) {
    const base = verts.length;
    for (let j = 0; j <= 4; j++) for (let i = 0; i <= 4; i++) verts.push([dx + i / 4, j / 4, 0]);
    for (let j = 0; j < 4; j++) {
      for (let i = 0; i < 4; i++) {
        const a = base + j * 5 + i;
        faces.push([a, a + 1, a + 6], [a, a + 6, a + 5]);
      }
    }
  }
  return { verts, faces };
}

async function startServer(...args) {
  assert.ok(SERVER_BIN, 'set HEATGEO_SERVER_BIN to the heatgeo-server binary');
  const dir = mkdtempSync(join(tmpdir(), 'heatgeo-js-'));
  const proc = spawn(SERVER_BIN, ['--port', '0', '--data-dir', join(dir, 'data'), ...args],
    { stdio: ['ignore', 'pipe', 'pipe'], env: { HEATGEO_DRAIN_SECONDS: '0', ...process.env } });
  let log = '';
  const port = await new Promise((resolve, reject) => {
    const deadline = setTimeout(() => reject(new Error('no port within 15 s:\n' + log)), 15000);
    const onData = (chunk) => {
      log += chunk;
      const m = log.match(/listening on [^\s:]+:(\d+)/i) || log.match(/127\.0\.0\.1:(\d+)/);
      if (m) {
        clearTimeout(deadline);
        resolve(Number(m[1]));
      }
    };
    proc.stdout.on('data', onData);
    proc.stderr.on('data', onData);
    proc.on('exit', (code) => reject(new Error(`server exited with ${code}:\n${log}`)));
  });
  const client = new Client(`http://127.0.0.1:${port}`);
  const deadline = Date.now() + 15000;
  while (!(await client.ready())) {
    assert.ok(Date.now() < deadline, 'server not ready within 15 s:\n' + log);
    await new Promise((r) => setTimeout(r, 50));
  }
  return { proc, dir, url: `http://127.0.0.1:${port}` };
}

describe('against the real server', () => {
  let server, client, mesh;
  const sphere = icosphere(3);

  before(async () => {
    server = await startServer();
    client = new Client(server.url);
    mesh = await client.upload(toOff(sphere), { format: 'off' });
  });
  after(() => {
    server.proc.kill('SIGTERM');
    rmSync(server.dir, { recursive: true, force: true });
  });

  test('upload returns the record, the same ID again', async () => {
    assert.match(mesh.id, /^[0-9a-f]{64}$/);
    assert.equal(mesh.vertices, sphere.verts.length);
    const again = await client.upload(new TextEncoder().encode(toOff(sphere)));
    assert.equal(again.id, mesh.id);
    assert.equal(again.created, false);
    const other = await client.upload(toOff(sphere), { format: 'off', time_factor: 2 });
    assert.notEqual(other.id, mesh.id);
  });

  test('distances follow great circles, zero at the source', async () => {
    const d = await client.distance(mesh.id, [0]);
    assert.ok(d instanceof Float32Array);
    assert.equal(d.length, sphere.verts.length);
    assert.equal(d[0], 0);
    const p = sphere.verts[0];
    let sum = 0, n = 0;
    sphere.verts.forEach((q, i) => {
      const truth = Math.acos(Math.max(-1, Math.min(1, p[0] * q[0] + p[1] * q[1] + p[2] * q[2])));
      if (truth > 0.3) {
        sum += Math.abs(d[i] - truth) / truth;
        n++;
      }
    });
    assert.ok(sum / n < 0.03, `mean relative error ${sum / n}`);
  });

  test('method exact gives the edge lengths to the neighbours', async () => {
    // On a convex polyhedron the geodesic between adjacent vertices is their edge.
    const d = await client.distance(mesh.id, [0], { binary: false, method: 'exact' });
    const p = sphere.verts[0];
    const neighbours = new Set(sphere.faces.filter((f) => f.includes(0)).flat().filter((v) => v !== 0));
    for (const v of neighbours) {
      const q = sphere.verts[v];
      const edge = Math.hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
      assert.ok(Math.abs(d[v] - edge) <= 1e-12, `vertex ${v}: ${d[v]} against ${edge}`);
    }
    const [first] = await client.distanceBatch(mesh.id, [[0]], { binary: false, method: 'exact' });
    assert.deepEqual(first, d);
    const ends = [...neighbours].slice(0, 3);
    const t = await client.table(mesh.id, [0, ...ends], { binary: false, method: 'exact' });
    ends.forEach((v, j) => {
      assert.ok(Math.abs(t.distances[0][j + 1] - d[v]) <= 1e-12, `table row 0, vertex ${v}`);
      assert.ok(Math.abs(t.distances[j + 1][0] - d[v]) <= 1e-12, `table column 0, vertex ${v}`);
    });
  });

  test('paths: surface curves near great circles, null across components', async () => {
    const exact = await client.distance(mesh.id, [0], { binary: false, method: 'exact' });
    const exactPaths = await client.path(mesh.id, 0, [100, 300], { method: 'exact' });
    for (const [k, t] of [[0, 100], [1, 300]]) {
      assert.ok(exactPaths[k].length >= exact[t] * (1 - 1e-9), `exact path ${k} below exact`);
      assert.ok(exactPaths[k].length <= exact[t] * 1.005, `exact path ${k}: ${exactPaths[k].length}`);
    }
    const paths = await client.path(mesh.id, 0, [100, 300, 0]);
    assert.equal(paths.length, 3);
    for (const [k, t] of [[0, 100], [1, 300]]) {
      const p = sphere.verts[0], q = sphere.verts[t];
      const truth = Math.acos(Math.max(-1, Math.min(1, p[0] * q[0] + p[1] * q[1] + p[2] * q[2])));
      assert.ok(Math.abs(paths[k].length - truth) / truth < 0.02, `length ${paths[k].length}`);
      const last = paths[k].points.at(-1).xyz;
      assert.ok(Math.hypot(last[0] - q[0], last[1] - q[1], last[2] - q[2]) < 1e-9);
    }
    assert.equal(paths[2].length, 0);
    await assert.rejects(client.path(mesh.id, 0, []), (e) => e.status === 400);
  });

  test('JSON equals float32 to float32 precision', async () => {
    const bin = await client.distance(mesh.id, [5]);
    const json = await client.distance(mesh.id, [5], { binary: false });
    assert.ok(Array.isArray(json));
    json.forEach((x, i) => assert.ok(Math.abs(x - bin[i]) <= 1e-6 * Math.max(1, x)));
  });

  test('a batch equals separate queries; targets and surface points', async () => {
    const sets = [[0], [10, 20], [{ face: 3, bary: [0.2, 0.3, 0.5] }]];
    const fields = await client.distanceBatch(mesh.id, sets);
    assert.equal(fields.length, 3);
    for (let k = 0; k < sets.length; k++) {
      const single = await client.distance(mesh.id, sets[k]);
      assert.deepEqual(Array.from(fields[k]), Array.from(single));
    }
    const full = await client.distance(mesh.id, [0], { binary: false });
    const at = await client.distance(mesh.id, [0], { targets: [4, 9], binary: false });
    assert.deepEqual(at, [full[4], full[9]]);
    const f = await client.distanceField(mesh.id, [0]);
    const max = Math.max(...full);
    assert.ok(Math.abs(f.max - max) <= 1e-6 * max, `max ${f.max} against ${max}`);
    assert.ok(f.solveMs >= 0);
  });

  test('nearest and table', async () => {
    const near = await client.nearest(mesh.id, [[0, 0, 3], [0.1, 0.2, 0.1]]);
    assert.equal(near.length, 2);
    assert.ok(near[0].distance >= 2 - 1e-12 && near[0].distance < 2.02, `${near[0].distance}`);
    const sources = [0, 10, { face: 3, bary: [0.2, 0.3, 0.5] }, { point: [0, 0, 1.5] }];
    const targets = [4, 9, 11];
    const json = await client.table(mesh.id, sources, { targets, binary: false });
    assert.equal(json.rows, 4);
    assert.equal(json.cols, 3);
    const bin = await client.table(mesh.id, sources, { targets });
    assert.ok(bin.distances instanceof Float32Array);
    assert.equal(bin.distances.length, 12);
    for (let i = 0; i < 4; i++) {
      const single = await client.distance(mesh.id, [sources[i]], { targets, binary: false });
      for (let j = 0; j < 3; j++) {
        assert.ok(Math.abs(json.distances[i][j] - single[j]) <= 1e-9 * Math.max(1, single[j]));
        assert.ok(Math.abs(bin.distances[3 * i + j] - single[j]) <= 1e-6 * Math.max(1, single[j]));
      }
    }
    await assert.rejects(client.table(mesh.id, [0], { targets: [] }),
      (e) => e instanceof ApiError && e.status === 400 && e.code === 'invalid_input');
  });

  test('unreachable is Infinity', async () => {
    const m = await client.upload(toOff(twoGrids()), { format: 'off' });
    for (const binary of [true, false]) {
      const d = Array.from(await client.distance(m.id, [0], { binary }));
      assert.ok(d.slice(0, 25).every(Number.isFinite));
      assert.ok(d.slice(25).every((x) => x === Infinity));
    }
  });

  test('geometry round-trips', async () => {
    const { positions, indices } = await client.geometry(mesh.id);
    assert.equal(positions.length, 3 * sphere.verts.length);
    assert.equal(indices.length, 3 * sphere.faces.length);
  });

  test('errors carry status and code', async () => {
    await assert.rejects(client.mesh('0'.repeat(64)),
      (e) => e instanceof ApiError && e.status === 404 && e.code === 'not_found' && Boolean(e.requestId));
    await assert.rejects(client.distance(mesh.id, [1e6]),
      (e) => e.status === 422 && e.code === 'out_of_range');
    await assert.rejects(client.upload('OFF\n3 1 0\n0 0 0\n', { format: 'off' }),
      (e) => e.status === 400);
    await assert.rejects(new Client('http://127.0.0.1:9').meshes(),
      (e) => e.status === 0 && e.code === 'unreachable');
  });

  test('list and delete', async () => {
    const m = await client.upload(toOff(twoGrids()), { format: 'off', boundary: 'neumann' });
    assert.ok((await client.meshes()).some((x) => x.id === m.id));
    await client.delete(m.id);
    assert.ok(!(await client.meshes()).some((x) => x.id === m.id));
    assert.equal((await client.prepare(mesh.id)).cache, 'hit');
    assert.ok(await client.healthy());
  });
});

describe('asynchronous uploads', () => {
  test('upload without waiting, then waitUntilReady', async () => {
    const server = await startServer();
    try {
      const client = new Client(server.url);
      const record = await client.upload(toOff(icosphere(4)), { format: 'off', wait: false });
      assert.ok(['preparing', 'ready'].includes(record.state), record.state);
      assert.equal(record.created, true);
      const ready = await client.waitUntilReady(record.id, { timeout: 60, poll: 0.05 });
      assert.equal(ready.state, 'ready');
      const d = await client.distance(record.id, [0]);
      assert.equal(d[0], 0);
      assert.equal(d.length, 2562);
    } finally {
      server.proc.kill('SIGTERM');
      rmSync(server.dir, { recursive: true, force: true });
    }
  });

  test('large files go asynchronously and resolve prepared', async () => {
    const server = await startServer();
    try {
      const client = new Client(server.url, { asyncUploadBytes: 1 });  // every file is large
      const mesh = await client.upload(toOff(icosphere(3)), { format: 'off' });
      assert.equal(mesh.state, 'ready');
      assert.equal(mesh.created, true);
      assert.ok('created_at' in mesh && !('placement' in mesh));  // the record, not a sync answer
    } finally {
      server.proc.kill('SIGTERM');
      rmSync(server.dir, { recursive: true, force: true });
    }
  });

  test('a failed preparation rejects with its error', async () => {
    const server = await startServer('--cache-mb', '1');
    try {
      const client = new Client(server.url);
      const record = await client.upload(toOff(icosphere(4)), { format: 'off', wait: false });
      await assert.rejects(client.waitUntilReady(record.id, { timeout: 60, poll: 0.05 }),
        (e) => e instanceof ApiError && e.status === 413 && e.code === 'too_large');
    } finally {
      server.proc.kill('SIGTERM');
      rmSync(server.dir, { recursive: true, force: true });
    }
  });

  test('waitUntilReady gives up at its timeout', async () => {
    const stub = createServer((req, res) => {
      res.writeHead(200, { 'Content-Type': 'application/json' });
      res.end(JSON.stringify({ id: 'a'.repeat(64), vertices: 3, faces: 1, state: 'preparing',
        phase: 'factorization', progress: 0.5 }));
    });
    await new Promise((r) => stub.listen(0, '127.0.0.1', r));
    try {
      const client = new Client(`http://127.0.0.1:${stub.address().port}`);
      await assert.rejects(client.waitUntilReady('a'.repeat(64), { timeout: 0.3, poll: 0.05 }),
        (e) => e instanceof TimeoutError && e.message.includes('factorization'));
    } finally {
      stub.close();
    }
  });
});

describe('retries', () => {
  let stub, url, script = [], seen = 0;
  before(async () => {
    stub = createServer((req, res) => {
      seen++;
      const status = script.length ? script.shift() : 200;
      const body = status >= 400 ? { error: { code: 'overloaded', message: 'busy' } } : { meshes: [] };
      res.writeHead(status, { 'Content-Type': 'application/json', 'Retry-After': '0' });
      res.end(JSON.stringify(body));
    });
    await new Promise((r) => stub.listen(0, '127.0.0.1', r));
    url = `http://127.0.0.1:${stub.address().port}`;
  });
  after(() => stub.close());

  test('503 and 429 are retried, then succeed', async () => {
    script = [503, 429];
    seen = 0;
    assert.deepEqual(await new Client(url, { retries: 2 }).meshes(), []);
    assert.equal(seen, 3);
  });

  test('retries are bounded', async () => {
    script = [503, 503, 503, 503];
    seen = 0;
    await assert.rejects(new Client(url, { retries: 2 }).meshes(),
      (e) => e.status === 503 && e.code === 'overloaded' && e.retryAfter === 0);
    assert.equal(seen, 3);
  });

  test('other errors are not retried', async () => {
    script = [500];
    seen = 0;
    await assert.rejects(new Client(url, { retries: 3 }).meshes(), (e) => e.status === 500);
    assert.equal(seen, 1);
  });
});
