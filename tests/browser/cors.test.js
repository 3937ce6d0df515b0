// CORS from a real browser: a page on another loopback origin calls
// the API. Allowed when its origin is in --cors-origins (simple GET, a JSON
// POST that needs a preflight, and the exposed X-Heatgeo-* headers of a
// float32 answer); refused by the browser when its origin is not.
'use strict';

const assert = require('node:assert/strict');
const { icosphere, launchBrowser, run, servePage, startServer, toOff } = require('./harness.js');

// What the foreign page runs: three calls, each reported as data or as the
// browser's error (a CORS refusal is a TypeError with no response).
async function callApi(api) {
  const out = {};
  const attempt = async (name, fn) => {
    try {
      out[name] = await fn();
    } catch (e) {
      out[name] = { failed: e.name + ': ' + e.message };
    }
  };
  await attempt('list', async () => (await fetch(api + '/v1/meshes')).json());
  const upload = await fetch(api + '/v1/meshes', { method: 'POST', body: window.meshOff }).catch(() => null);
  const id = upload && upload.ok ? (await upload.json()).id : null;
  await attempt('upload', async () => ({ id }));
  await attempt('distance', async () => {
    const r = await fetch(`${api}/v1/meshes/${window.knownId}/distance`, {
      method: 'POST',
      headers: { 'Content-Type': 'application/json', Accept: 'application/octet-stream' },
      body: JSON.stringify({ sources: [{ face: 0, bary: [1, 1, 1] }] }),
    });
    return { status: r.status, count: r.headers.get('X-Heatgeo-Count'),
      fields: r.headers.get('X-Heatgeo-Fields'), bytes: (await r.arrayBuffer()).byteLength };
  });
  return out;
}

run('browser_cors', async (cleanup) => {
  const page = '<!doctype html><title>foreign page</title><p>another origin</p>';
  const allowedSite = await servePage(page);
  cleanup(() => allowedSite.close());
  const otherSite = await servePage(page);
  cleanup(() => otherSite.close());
  assert.notEqual(allowedSite.origin, otherSite.origin);

  const server = await startServer(['--cors-origins', allowedSite.origin]);
  cleanup(() => server.stop());
  const mesh = toOff(icosphere(2));
  const known = await (await fetch(server.url + '/v1/meshes', { method: 'POST', body: mesh })).json();
  const vertices = known.vertices;

  const browser = await launchBrowser();
  cleanup(() => browser.close());
  const context = await browser.newContext();
  const tab = await context.newPage();

  const visit = async (origin) => {
    await tab.goto(origin + '/');
    await tab.evaluate(([off, id]) => {
      window.meshOff = off;
      window.knownId = id;
    }, [mesh, known.id]);
    return tab.evaluate(callApi, server.url);
  };

  // Allowed origin: everything works, including reading the exposed headers.
  const ok = await visit(allowedSite.origin);
  assert.equal(ok.list.count, 1, JSON.stringify(ok));
  assert.equal(ok.upload.id, known.id);
  assert.deepEqual(ok.distance, { status: 200, count: String(vertices), fields: '1', bytes: 4 * vertices });

  // Not configured: the browser refuses to hand over any response.
  const refused = await visit(otherSite.origin);
  for (const call of ['list', 'distance']) {
    assert.match(refused[call].failed ?? '', /^TypeError/, `${call}: ${JSON.stringify(refused[call])}`);
  }
  assert.equal(refused.upload.id, null);
  // The JSON POST went through a preflight (the server's access log; the
  // page's own request events do not show preflights).
  assert.match(server.log(), /method=OPTIONS path="\/v1\/meshes\/[0-9a-f]{64}\/distance"/);

  // The server's side of it, without a browser: a preflight from the other
  // origin gets no Access-Control-Allow-* headers, the allowed one does.
  const preflight = async (origin) => fetch(server.url + '/v1/meshes/' + known.id + '/distance', {
    method: 'OPTIONS',
    headers: { Origin: origin, 'Access-Control-Request-Method': 'POST',
      'Access-Control-Request-Headers': 'content-type' },
  });
  const good = await preflight(allowedSite.origin);
  assert.equal(good.headers.get('access-control-allow-origin'), allowedSite.origin);
  assert.match(good.headers.get('access-control-allow-methods'), /POST/);
  const bad = await preflight(otherSite.origin);
  assert.equal(bad.headers.get('access-control-allow-origin'), null);
  assert.equal(bad.headers.get('access-control-allow-methods'), null);
});
