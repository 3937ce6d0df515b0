// The viewer against a server with API keys (--api-keys): the page
// asks for a key when the API answers 401, says so when the key is wrong, and
// with the right one uploads and queries, sending it on every call.
'use strict';

const assert = require('node:assert/strict');
const { execFileSync } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { icosphere, launchBrowser, run, startServer, toOff } = require('./harness.js');

run('browser_auth', async (cleanup) => {
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'heatgeo-auth-'));
  cleanup(() => fs.rmSync(tmp, { recursive: true, force: true }));
  const [key, line] = execFileSync(process.env.HEATGEO_CLI_BIN, ['keygen', 'web', '--role', 'write'])
    .toString().trim().split('\n');
  const keys = path.join(tmp, 'keys.json');
  fs.writeFileSync(keys, JSON.stringify({ clients: [JSON.parse(line)] }));
  const spherePath = path.join(tmp, 'sphere.off');
  fs.writeFileSync(spherePath, toOff(icosphere(3)));

  const server = await startServer(['--api-keys', keys]);
  cleanup(() => server.stop());
  const browser = await launchBrowser();
  cleanup(() => browser.close());
  const page = await browser.newPage({ viewport: { width: 1024, height: 700 } });
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));

  // The page itself needs no key; the API does.
  await page.goto(server.url + '/');
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error .error-text'), /needs an API key.*Enter one under "API key"/);
  assert.ok(await page.isVisible('#key-section'));

  await page.fill('#api-key', 'hg_not-a-key-of-this-server-0000000000000000');
  await page.click('#key-form button');
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error .error-text'), /not valid.*Check the key/);

  await page.fill('#api-key', key);
  await page.click('#key-form button');
  await page.waitForFunction(() => document.querySelector('#mesh-list option').textContent.includes('No meshes'));
  assert.ok(await page.isHidden('#error'));
  assert.equal(await page.evaluate(() => localStorage.length), 0, 'the key is not kept beyond the tab');

  await page.setInputFiles('#file', spherePath);
  await page.waitForSelector('#status[data-state="ready"]');
  const box = await page.locator('#canvas').boundingBox();
  const request = page.waitForRequest((r) => r.url().endsWith('/distance'));
  await page.mouse.click(box.x + box.width / 2, box.y + box.height / 2);
  assert.equal((await request).headers().authorization, `Bearer ${key}`);
  await page.waitForSelector('body[data-field-version="1"]');

  // The mesh is this client's: listed with the key, refused without one.
  const listed = await (await fetch(server.url + '/v1/meshes', { headers: { Authorization: `Bearer ${key}` } })).json();
  assert.equal(listed.count, 1);
  assert.equal((await fetch(server.url + '/v1/meshes')).status, 401);
  assert.deepEqual(pageErrors, []);
});
