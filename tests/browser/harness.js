// Shared helpers for the browser tests: the real heatgeo-server on a free
// loopback port with a temporary data directory, Debian's chromium driven by
// playwright-core, a generated icosphere, and PNG pixels read back.
'use strict';

const assert = require('node:assert/strict');
const { spawn } = require('node:child_process');
const fs = require('node:fs');
const http = require('node:http');
const net = require('node:net');
const os = require('node:os');
const path = require('node:path');
const { chromium } = require('playwright-core');

const kServerBin = process.env.HEATGEO_SERVER_BIN;

function freePort() {
  return new Promise((resolve, reject) => {
    const s = net.createServer();
    s.once('error', reject);
    s.listen(0, '127.0.0.1', () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

// Resolves with {url, port, stop()} once /readyz answers 200.
async function startServer(args = [], bin = kServerBin) {
  assert.ok(bin, 'set HEATGEO_SERVER_BIN to the heatgeo-server binary');
  const dataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'heatgeo-browser-'));
  const port = await freePort();
  // No drain after SIGTERM unless a test asks for one: stops stay quick.
  const env = { HEATGEO_DRAIN_SECONDS: '0', ...process.env };
  const proc = spawn(bin, ['--port', String(port), '--data-dir', dataDir, ...args],
    { stdio: ['ignore', 'pipe', 'pipe'], env });
  let log = '';
  proc.stdout.on('data', (d) => (log += d));
  proc.stderr.on('data', (d) => (log += d));
  const exited = new Promise((resolve) => proc.once('exit', resolve));
  const url = `http://127.0.0.1:${port}`;
  const stop = async () => {
    if (proc.exitCode === null && proc.signalCode === null) {
      proc.kill('SIGTERM');
      const timer = setTimeout(() => proc.kill('SIGKILL'), 10000);
      await exited;
      clearTimeout(timer);
    }
    fs.rmSync(dataDir, { recursive: true, force: true });
  };
  const deadline = Date.now() + 15000;
  for (;;) {
    if (proc.exitCode !== null) throw new Error(`server exited with ${proc.exitCode}:\n${log}`);
    try {
      const r = await fetch(url + '/readyz');
      if (r.status === 200) break;
    } catch {
      // not listening yet
    }
    if (Date.now() > deadline) {
      await stop();
      throw new Error('server did not become ready:\n' + log);
    }
    await new Promise((r) => setTimeout(r, 50));
  }
  return { url, port, stop, log: () => log };
}

// Headless chromium with SwiftShader WebGL and no network of its own.
async function launchBrowser() {
  return chromium.launch({
    executablePath: '/usr/bin/chromium',
    headless: true,
    chromiumSandbox: false,
    args: ['--no-sandbox', '--disable-background-networking', '--disable-component-update',
      '--disable-default-apps', '--no-first-run', '--use-angle=swiftshader',
      '--enable-unsafe-swiftshader', '--disable-gpu-sandbox'],
  });
}

// A unit icosphere: `level` 1-to-4 subdivisions of the icosahedron, vertices
// pushed onto the sphere. Same construction as tests/server/harness.py.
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
      const key = Math.min(a, b) * 1e6 + Math.max(a, b);
      if (!cache.has(key)) {
        verts.push([0, 1, 2].map((k) => (verts[a][k] + verts[b][k]) / 2));
        cache.set(key, verts.length - 1);
      }
      return cache.get(key);
    };
    const next = [];
    for (const [a, b, c] of faces) {
      const ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      next.push([a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]);
    }
    faces = next;
  }
  const vertices = verts.map((v) => {
    const n = Math.hypot(...v);
    return v.map((x) => x / n);
  });
  return { vertices, faces };
}

function toOff({ vertices, faces }) {
  return ['OFF', `${vertices.length} ${faces.length} 0`,
    ...vertices.map((v) => v.join(' ')), ...faces.map((f) => '3 ' + f.join(' ')), ''].join('\n');
}

// Decodes an 8-bit RGB or RGBA PNG (what chromium's screenshots are) into
// {width, height, pixel(x, y) -> [r, g, b]}. Our own few lines rather than a
// package: non-interlaced, the five standard filters.
function decodePng(buffer) {
  const zlib = require('node:zlib');
  assert.equal(buffer.subarray(1, 4).toString('latin1'), 'PNG');
  let offset = 8;
  let width = 0, height = 0, channels = 0;
  const idat = [];
  while (offset < buffer.length) {
    const length = buffer.readUInt32BE(offset);
    const type = buffer.subarray(offset + 4, offset + 8).toString('latin1');
    const data = buffer.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      width = data.readUInt32BE(0);
      height = data.readUInt32BE(4);
      assert.equal(data[8], 8, 'bit depth');
      channels = { 2: 3, 6: 4 }[data[9]];
      assert.ok(channels, 'colour type ' + data[9]);
      assert.equal(data[12], 0, 'interlaced PNG');
    } else if (type === 'IDAT') {
      idat.push(data);
    }
    offset += 12 + length;
  }
  const raw = zlib.inflateSync(Buffer.concat(idat));
  const stride = width * channels;
  const out = Buffer.alloc(stride * height);
  for (let y = 0; y < height; y++) {
    const filter = raw[y * (stride + 1)];
    const line = raw.subarray(y * (stride + 1) + 1, (y + 1) * (stride + 1));
    for (let x = 0; x < stride; x++) {
      const a = x >= channels ? out[y * stride + x - channels] : 0;
      const b = y > 0 ? out[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? out[(y - 1) * stride + x - channels] : 0;
      let v = line[x];
      if (filter === 1) v += a;
      else if (filter === 2) v += b;
      else if (filter === 3) v += (a + b) >> 1;
      else if (filter === 4) {
        const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
        v += pa <= pb && pa <= pc ? a : pb <= pc ? b : c;
      }
      out[y * stride + x] = v & 0xff;
    }
  }
  return {
    width, height,
    pixel: (x, y) => [0, 1, 2].map((k) => out[y * stride + x * channels + k]),
  };
}

// A tiny static HTTP server on a free loopback port serving `html` at /.
async function servePage(html) {
  const port = await freePort();
  const server = http.createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html; charset=utf-8' });
    res.end(html);
  });
  await new Promise((resolve) => server.listen(port, '127.0.0.1', resolve));
  return { origin: `http://127.0.0.1:${port}`, close: () => new Promise((r) => server.close(r)) };
}

// Runs `body` and exits non-zero on failure; `cleanups` run either way.
async function run(name, body) {
  const cleanups = [];
  const started = Date.now();
  let failed = false;
  try {
    await body((fn) => cleanups.push(fn));
  } catch (e) {
    failed = true;
    console.error(`FAIL ${name}:`, e);
  }
  for (const fn of cleanups.reverse()) {
    try {
      await fn();
    } catch (e) {
      console.error('cleanup failed:', e);
    }
  }
  if (!failed) console.log(`PASS ${name} (${((Date.now() - started) / 1000).toFixed(1)} s)`);
  process.exit(failed ? 1 : 0);
}

module.exports = { decodePng, freePort, icosphere, launchBrowser, run, servePage, startServer, toOff };
