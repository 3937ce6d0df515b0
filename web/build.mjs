// Builds the viewer: copies src/ and the three.js ES modules it imports into
// --out. No bundler: the page loads native ES modules through an import map,
// so the only build step is choosing which files of the pinned packages ship.
import { cpSync, mkdirSync, rmSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const arg = (name, fallback) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : fallback;
};
const modules = arg('--modules', join(here, 'node_modules'));
const out = arg('--out', join(here, 'dist'));

const vendored = [
  ['three/build/three.module.js', 'vendor/three/three.module.js'],
  ['three/build/three.core.js', 'vendor/three/three.core.js'],
  ['three/examples/jsm/controls/OrbitControls.js', 'vendor/three/OrbitControls.js'],
  ['three/LICENSE', 'vendor/three/LICENSE'],
  ['three-mesh-bvh/build/index.module.js', 'vendor/three-mesh-bvh/index.module.js'],
  ['three-mesh-bvh/LICENSE', 'vendor/three-mesh-bvh/LICENSE'],
];

rmSync(out, { recursive: true, force: true });
mkdirSync(out, { recursive: true });
cpSync(join(here, 'src'), out, { recursive: true });
// The JavaScript client, which api.js imports from beside it.
cpSync(join(here, '..', 'clients', 'js', 'heatgeo.js'), join(out, 'heatgeo.js'));
for (const [from, to] of vendored) {
  mkdirSync(dirname(join(out, to)), { recursive: true });
  cpSync(join(modules, from), join(out, to));
}
console.log(`web viewer built in ${out}`);
