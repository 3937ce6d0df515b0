// The installed layout: `cmake --install` puts the viewer in
// <prefix>/share/heatgeo/web, and the installed heatgeo-server serves it with
// no flags, byte for byte what the build made.
'use strict';

const assert = require('node:assert/strict');
const { execFileSync } = require('node:child_process');
const fs = require('node:fs');
const os = require('node:os');
const path = require('node:path');
const { run, startServer } = require('./harness.js');

run('browser_install', async (cleanup) => {
  const buildDir = process.env.HEATGEO_BUILD_DIR;
  const dist = process.env.HEATGEO_WEB_DIST;
  assert.ok(buildDir && dist, 'set HEATGEO_BUILD_DIR and HEATGEO_WEB_DIST');
  const prefix = fs.mkdtempSync(path.join(os.tmpdir(), 'heatgeo-prefix-'));
  cleanup(() => fs.rmSync(prefix, { recursive: true, force: true }));
  execFileSync('cmake', ['--install', buildDir, '--prefix', prefix], { stdio: 'ignore' });
  const installed = path.join(prefix, 'share', 'heatgeo', 'web');
  assert.ok(fs.existsSync(path.join(installed, 'index.html')));

  const server = await startServer([], path.join(prefix, 'bin', 'heatgeo-server'));
  cleanup(() => server.stop());
  assert.match(server.log(), new RegExp(`web_root=${installed.replace(/[.*+?^${}()|[\]\\]/g, '\\$&')}`));
  for (const [file, type] of [['index.html', 'text/html; charset=utf-8'], ['main.js', 'text/javascript; charset=utf-8'],
    ['vendor/three/three.module.js', 'text/javascript; charset=utf-8'], ['style.css', 'text/css; charset=utf-8']]) {
    const r = await fetch(`${server.url}/${file === 'index.html' ? '' : file}`);
    assert.equal(r.status, 200, file);
    assert.equal(r.headers.get('content-type'), type, file);
    assert.ok(Buffer.from(await r.arrayBuffer()).equals(fs.readFileSync(path.join(dist, file))), file);
  }
});
