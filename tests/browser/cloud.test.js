// The web viewer on a point cloud: an xyz upload is drawn as splats, a click
// sends the nearest point's index as the source, and the splats take the
// distance colours. Checked against the test's own copy of the points and
// the screenshot's pixels.
'use strict';

const assert = require('node:assert/strict');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { decodePng, launchBrowser, run, startServer } = require('./harness.js');

const kBackground = [244, 245, 247];  // the page's clear colour

function fibonacciSphere(n) {
  const golden = Math.PI * (3 - Math.sqrt(5));
  return Array.from({ length: n }, (_, i) => {
    const z = 1 - (2 * (i + 0.5)) / n;
    const r = Math.sqrt(1 - z * z);
    return [r * Math.cos(golden * i), r * Math.sin(golden * i), z];
  });
}

// Pixels unlike the background in `before`, and the share of them coloured in `shot`.
function colourStats(before, shot) {
  let cloud = 0, coloured = 0;
  for (let y = 0; y < before.height; y += 2) {
    for (let x = 0; x < before.width; x += 2) {
      const b = before.pixel(x, y);
      if (Math.max(...b.map((v, i) => Math.abs(v - kBackground[i]))) < 12) continue;
      cloud++;
      const p = shot.pixel(x, y);
      if (Math.max(...p) - Math.min(...p) > 40) coloured++;
    }
  }
  return { cloud, coloured: coloured / cloud };
}

run('browser_cloud', async (cleanup) => {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'heatgeo-cloud-'));
  cleanup(() => fs.rmSync(tmp, { recursive: true, force: true }));
  const points = fibonacciSphere(3000);
  const cloudPath = path.join(tmp, 'sphere.xyz');
  fs.writeFileSync(cloudPath, points.map((p) => p.join(' ')).join('\n') + '\n');

  const server = await startServer([]);
  cleanup(() => server.stop());
  const browser = await launchBrowser();
  cleanup(() => browser.close());
  const page = await browser.newPage({ viewport: { width: 1024, height: 700 } });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));

  await page.goto(server.url + '/');
  await page.waitForFunction(() => window.heatgeoViewer !== undefined);
  const uploaded = page.waitForResponse((r) => r.url().includes('/v1/meshes') && r.request().method() === 'POST');
  await page.setInputFiles('#file', cloudPath);
  assert.equal((await uploaded).status(), 201);
  await page.waitForSelector('#status[data-state="ready"]');
  assert.equal(await page.evaluate(() => window.heatgeoViewer.state.cloud), true);

  const canvas = page.locator('#canvas');
  const box = await canvas.boundingBox();
  const centre = { x: box.x + box.width / 2, y: box.y + box.height / 2 };
  await page.mouse.move(box.x + 5, box.y + 5);
  const before = decodePng(await canvas.screenshot());
  const drawn = colourStats(before, before);
  assert.ok(drawn.cloud > 2000, `the splats cover ${drawn.cloud} sampled pixels`);
  assert.ok(drawn.coloured < 0.03, `unsolved splats are grey: ${JSON.stringify(drawn)}`);

  // ---- a click sends the index of a point facing the camera
  const request = page.waitForRequest((r) => r.url().endsWith('/distance'));
  await page.mouse.click(centre.x, centre.y);
  const sources = (await request).postDataJSON().sources;
  assert.equal(sources.length, 1);
  const v = sources[0];
  assert.ok(Number.isInteger(v) && v >= 0 && v < points.length, `source ${JSON.stringify(v)}`);
  const cam = await page.evaluate(() => {
    const { camera, controls } = window.heatgeoViewer;
    return camera.position.toArray().map((x, i) => x - controls.target.toArray()[i]);
  });
  const cos = points[v].reduce((s, x, i) => s + x * cam[i], 0) / Math.hypot(...cam);
  assert.ok(cos > 0.98, `picked point ${points[v]} does not face the camera ${cam}`);

  await page.waitForSelector('body[data-field-version="1"]');
  const after = colourStats(before, decodePng(await canvas.screenshot()));
  assert.ok(after.coloured > 0.9, `solved splats are coloured: ${JSON.stringify(after)}`);
  assert.deepEqual(pageErrors, []);
});
