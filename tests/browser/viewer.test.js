// The web viewer in a real browser: upload through the file input,
// click the surface, and check what reaches the API and the screen against
// independent truth (the test's own copy of the mesh, great-circle distances
// on the unit sphere, the API asked directly, the screenshot's pixels).
'use strict';

const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { decodePng, icosphere, launchBrowser, run, startServer, toOff } = require('./harness.js');

const kMaxVertices = 5000;  // the server's limit: level 4 (2562) fits, level 5 (10242) does not
const kMaxUploadBytes = 2000000;  // level 5 (0.6 MB) is under it, level 6 (4 MB) over
const kBackground = [244, 245, 247];  // the page's clear colour

const sub = (a, b) => a.map((x, i) => x - b[i]);
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const unit = (a) => a.map((x) => x / Math.hypot(...a));
const angle = (a, b) => Math.acos(Math.min(1, Math.max(-1, dot(unit(a), unit(b)))));

function pointOf(mesh, { face, bary }) {
  const f = mesh.faces[face];
  return [0, 1, 2].map((k) => bary.reduce((s, w, i) => s + w * mesh.vertices[f[i]][k], 0));
}

// Fractions of the mesh's pixels (those unlike the background in `before`)
// that are grey and that are coloured, in `shot`.
function colourStats(before, shot) {
  let mesh = 0, grey = 0, coloured = 0;
  for (let y = 0; y < before.height; y += 2) {
    for (let x = 0; x < before.width; x += 2) {
      const b = before.pixel(x, y);
      if (Math.max(...b.map((v, i) => Math.abs(v - kBackground[i]))) < 12) continue;
      mesh++;
      const p = shot.pixel(x, y);
      const chroma = Math.max(...p) - Math.min(...p);
      if (chroma < 12) grey++;
      if (chroma > 40) coloured++;
    }
  }
  return { mesh, grey: grey / mesh, coloured: coloured / mesh };
}

run('browser_viewer', async (cleanup) => {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'heatgeo-viewer-'));
  cleanup(() => fs.rmSync(tmp, { recursive: true, force: true }));
  const sphere = icosphere(4);
  const spherePath = path.join(tmp, 'sphere.off');
  fs.writeFileSync(spherePath, toOff(sphere));

  // No --web-root: the server must find the build tree's viewer by itself.
  const server = await startServer(['--max-vertices', String(kMaxVertices),
    '--max-upload-bytes', String(kMaxUploadBytes)]);
  cleanup(() => server.stop());
  const browser = await launchBrowser();
  cleanup(() => browser.close());
  const page = await browser.newPage({ viewport: { width: 1024, height: 700 } });

  const pageErrors = [];
  const foreign = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('request', (r) => {
    if (!r.url().startsWith(server.url + '/') && !r.url().startsWith('data:')) foreign.push(r.url());
  });
  // Every status the page shows, in order (it may pass through some quickly).
  await page.addInitScript(() => {
    window.seenStates = [];
    new MutationObserver(() => {
      const s = document.getElementById('status')?.dataset.state;
      if (s && window.seenStates.at(-1) !== s) window.seenStates.push(s);
    }).observe(document, { subtree: true, attributes: true, attributeFilter: ['data-state'] });
  });

  await page.goto(server.url + '/');
  await page.waitForFunction(() => window.heatgeoViewer !== undefined);
  assert.equal(await page.title(), 'heatgeo viewer');

  // ---- upload through the file input
  const uploaded = page.waitForResponse((r) => r.url().includes('/v1/meshes?') && r.request().method() === 'POST');
  await page.setInputFiles('#file', spherePath);
  const uploadResponse = await uploaded;
  assert.equal(uploadResponse.status(), 201);
  await page.waitForSelector('#status[data-state="ready"]');
  // The same file sent by the test itself names the same stored mesh.
  const again = await (await fetch(`${server.url}/v1/meshes`, { method: 'POST', body: fs.readFileSync(spherePath) })).json();
  assert.equal(again.created, false);
  const meshId = again.id;
  assert.equal(await page.evaluate(() => window.heatgeoViewer.state.id), meshId);
  const seen = await page.evaluate(() => window.seenStates);
  for (const s of ['uploading', 'preparing', 'loading', 'ready']) {
    assert.ok(seen.includes(s), `status ${s} was never shown (saw ${seen})`);
  }
  assert.match(await page.textContent('#mesh-info'), /2,562/);
  await page.waitForFunction((id) => document.getElementById('mesh-list').value === id, meshId);

  const canvas = page.locator('#canvas');
  const box = await canvas.boundingBox();
  const centre = { x: box.x + box.width / 2, y: box.y + box.height / 2 };
  await page.mouse.move(box.x + 5, box.y + 5);  // off the sphere
  const beforePng = await canvas.screenshot();
  if (process.env.HEATGEO_DEBUG_DIR) fs.writeFileSync(path.join(process.env.HEATGEO_DEBUG_DIR, 'before.png'), beforePng);
  const before = decodePng(beforePng);
  const shaded = colourStats(before, before);
  assert.ok(shaded.mesh > 2000, `the sphere covers ${shaded.mesh} sampled pixels`);
  assert.ok(shaded.grey > 0.97, `unshaded render is grey: ${JSON.stringify(shaded)}`);

  // ---- a click puts one surface-point source where the ray meets the sphere
  let request = page.waitForRequest((r) => r.url().endsWith(`/v1/meshes/${meshId}/distance`));
  await page.mouse.click(centre.x, centre.y);
  let sent = await request;
  assert.equal(sent.method(), 'POST');
  assert.equal(sent.headers().accept, 'application/octet-stream');
  const first = sent.postDataJSON();
  assert.equal(first.sources.length, 1);
  const source = first.sources[0];
  assert.ok(Number.isInteger(source.face) && source.face >= 0 && source.face < sphere.faces.length);
  assert.equal(source.bary.length, 3);
  assert.ok(source.bary.every((w) => w >= 0));
  assert.ok(Math.abs(source.bary.reduce((a, b) => a + b) - 1) < 1e-9);
  // The canvas centre looks at the sphere's centre, so the hit is the point
  // facing the camera: within the icosphere's flat-face sag of it.
  const cam = await page.evaluate(() => {
    const { camera, controls } = window.heatgeoViewer;
    return { eye: camera.position.toArray(), target: controls.target.toArray() };
  });
  const clicked = pointOf(sphere, source);
  const towardsEye = sub(cam.eye, cam.target);
  assert.ok(angle(clicked, towardsEye) < 0.01, `hit ${clicked} is not facing the camera ${towardsEye}`);
  assert.ok(Math.hypot(...clicked) > 0.99 && Math.hypot(...clicked) <= 1 + 1e-6);

  await page.waitForSelector('body[data-field-version="1"]');
  // Drawn in the first frame after the response arrived.
  assert.equal(await page.evaluate(() => document.body.dataset.fieldFrames), '1');
  const field1 = decodePng(await canvas.screenshot());
  const coloured = colourStats(before, field1);
  assert.ok(coloured.coloured > 0.6, `the field colours the sphere: ${JSON.stringify(coloured)}`);

  // ---- shift-click adds a second source, keeping the first
  request = page.waitForRequest((r) => r.url().endsWith('/distance'));
  await page.keyboard.down('Shift');
  await page.mouse.click(centre.x - box.height * 0.22, centre.y + box.height * 0.12);
  await page.keyboard.up('Shift');
  sent = await request;
  const sources = sent.postDataJSON().sources;
  assert.equal(sources.length, 2);
  assert.deepEqual(sources[0], source);
  await page.waitForSelector('body[data-field-version="2"]');
  assert.equal(await page.textContent('#source-count'), '2 sources');

  // ---- Alt-click sets a target: the path from the first source is drawn on
  // the surface and its length shown, close to the great circle
  const pathRequest = page.waitForRequest((r) => r.url().endsWith(`/v1/meshes/${meshId}/path`));
  await page.keyboard.down('Alt');
  await page.mouse.click(centre.x + box.height * 0.25, centre.y + box.height * 0.1);
  await page.keyboard.up('Alt');
  const pathSent = (await pathRequest).postDataJSON();
  assert.deepEqual(pathSent.source, source);
  assert.equal(pathSent.targets.length, 1);
  await page.waitForSelector('#path-info[data-length]');
  const drawn = await page.evaluate(() => {
    const { scene, state } = window.heatgeoViewer;
    const line = scene.children.find((c) => c.isLine);
    return {
      length: Number(document.getElementById('path-info').dataset.length),
      text: document.getElementById('path-info').textContent,
      points: state.path.points.length,
      drawnPoints: line.geometry.getAttribute('position').count,
    };
  });
  assert.ok(drawn.points >= 2, `path of ${drawn.points} points`);
  assert.equal(drawn.drawnPoints, drawn.points);
  assert.match(drawn.text, /^Path length [0-9.]+ \(\d+ points\)$/);
  const arc = angle(pointOf(sphere, source), pointOf(sphere, pathSent.targets[0]));
  assert.ok(arc > 0.2 && Math.abs(drawn.length - arc) / arc < 0.03, `path ${drawn.length}, arc ${arc}`);
  assert.equal(await page.textContent('#source-count'), '2 sources');

  // ---- hovering shows the distance the API returns there
  const hoverAt = { x: centre.x + box.height * 0.2, y: centre.y - box.height * 0.15 };
  await page.mouse.move(hoverAt.x, hoverAt.y);
  await page.waitForFunction(() => document.getElementById('hover-distance').dataset.face !== undefined);
  const hover = await page.evaluate(() => {
    const el = document.getElementById('hover-distance');
    return { text: el.textContent, face: Number(el.dataset.face), bary: el.dataset.bary.split(',').map(Number),
      tooltip: document.getElementById('tooltip').textContent };
  });
  const shown = Number(hover.text);
  assert.ok(Number.isFinite(shown), `hover shows ${hover.text}`);
  assert.equal(hover.tooltip, hover.text);
  const apiAnswer = await (await fetch(`${server.url}/v1/meshes/${meshId}/distance`, {
    method: 'POST',
    headers: { 'Content-Type': 'application/json' },
    body: JSON.stringify({ sources, targets: [{ face: hover.face, bary: hover.bary }] }),
  })).json();
  const fromApi = apiAnswer.distances[0];
  // 4 significant digits on screen, float32 in the field.
  assert.ok(Math.abs(shown - fromApi) <= 6e-4 * fromApi + 1e-6, `hover ${shown}, API ${fromApi}`);
  // And the API is right: great-circle distance to the nearer source.
  const hovered = pointOf(sphere, hover);
  const exact = Math.min(...sources.map((s) => angle(pointOf(sphere, s), hovered)));
  assert.ok(exact > 0.2, `hover point ${exact} rad from the sources`);
  assert.ok(Math.abs(fromApi - exact) / exact < 0.03, `API ${fromApi}, great circle ${exact}`);
  console.log(`hover: shown ${shown}, API ${fromApi}, great circle ${exact.toFixed(4)}`);

  // The README's picture.
  const shotPath = process.env.HEATGEO_SCREENSHOT || path.join(tmp, 'viewer.png');
  await page.screenshot({ path: shotPath });
  console.log('screenshot:', shotPath);

  // ---- isoline spacing is adjustable and redraws
  const spacingBefore = await page.textContent('#spacing-value');
  await page.fill('#spacing', '20');
  assert.notEqual(await page.textContent('#spacing-value'), spacingBefore);

  // ---- clearing removes the field
  await page.click('#clear');
  await page.mouse.move(box.x + 5, box.y + 5);
  await page.waitForFunction(() => !window.heatgeoViewer.state.field);
  // The canvas repaints on a later animation frame: poll its pixels.
  const clearDeadline = Date.now() + 10000;
  let cleared = colourStats(before, decodePng(await canvas.screenshot()));
  while (cleared.grey <= 0.97 && Date.now() < clearDeadline) {
    await new Promise((r) => setTimeout(r, 50));
    cleared = colourStats(before, decodePng(await canvas.screenshot()));
  }
  assert.ok(cleared.grey > 0.97, `cleared render is grey again: ${JSON.stringify(cleared)}`);

  // ---- a broken file shows the server's reason
  const broken = 'OFF\n4 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n';
  const expected = (await (await fetch(`${server.url}/v1/meshes?format=off`, { method: 'POST', body: broken })).json()).error;
  await page.setInputFiles('#file', { name: 'broken.off', mimeType: 'application/octet-stream', buffer: Buffer.from(broken) });
  await page.waitForSelector('#error:not([hidden])');
  let message = await page.textContent('#error .error-text');
  assert.ok(message.includes(expected.message), `error shown: ${message}; server said ${expected.message}`);
  assert.match(message, /could not be read/);
  await page.click('#error .dismiss');

  // ---- a mesh over the server's limit
  await page.setInputFiles('#file', { name: 'big.off', mimeType: 'application/octet-stream', buffer: Buffer.from(toOff(icosphere(5))) });
  await page.waitForSelector('#error:not([hidden])');
  message = await page.textContent('#error .error-text');
  assert.match(message, /too large for this server/);
  assert.match(message, new RegExp(String(kMaxVertices)));
  await page.click('#error .dismiss');

  // ---- a body over the upload limit: refused before it is read
  const huge = Buffer.from(toOff(icosphere(6)));
  assert.ok(huge.length > kMaxUploadBytes);
  await page.setInputFiles('#file', { name: 'huge.off', mimeType: 'application/octet-stream', buffer: huge });
  await page.waitForSelector('#error:not([hidden])');
  message = await page.textContent('#error .error-text');
  assert.match(message, /too large for this server|over the server's upload limit/);
  assert.match(message, new RegExp(String(kMaxUploadBytes) + '|--max-upload-bytes'));
  await page.click('#error .dismiss');

  // ---- a file dropped on the page is uploaded too
  const small = icosphere(2);
  const dropped = await page.evaluateHandle((text) => {
    const dt = new DataTransfer();
    dt.items.add(new File([text], 'dropped.off'));
    return dt;
  }, toOff(small));
  await page.dispatchEvent('#view', 'drop', { dataTransfer: dropped });
  await page.waitForFunction((n) => window.heatgeoViewer.state.positions?.length === 3 * n, small.vertices.length);
  await page.waitForSelector('#status[data-state="ready"]');
  assert.match(await page.textContent('#mesh-info'), /162/);

  // ---- a fresh page picks the stored mesh from the list
  await page.reload();
  await page.waitForFunction((id) => [...document.querySelectorAll('#mesh-list option')].some((o) => o.value === id), meshId);
  await page.selectOption('#mesh-list', meshId);
  await page.waitForSelector('#status[data-state="ready"]');
  assert.equal(await page.evaluate(() => window.heatgeoViewer.state.id), meshId);
  request = page.waitForRequest((r) => r.url().endsWith('/distance'));
  await page.mouse.click(centre.x, centre.y);
  assert.equal((await request).postDataJSON().sources.length, 1);
  await page.waitForSelector('body[data-field-version="1"]');

  // ---- the server going away is reported, not a blank page
  await server.stop();
  await page.click('#refresh');
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error .error-text'), /cannot reach the heatgeo server/);

  assert.deepEqual(pageErrors, []);
  assert.deepEqual(foreign, [], 'the page fetched nothing but its own server');
});
