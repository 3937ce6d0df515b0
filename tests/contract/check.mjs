// Checks proto/openapi.yaml with tools nobody here wrote, pinned in
// package-lock.json: swagger-parser validates it against the OpenAPI 3.1
// schema, Redocly's linter applies its recommended-strict rules, and
// openapi-typescript turns it into TypeScript types that must compile
// against the JavaScript client and the viewer's API module
// (types_check.ts). No network: every reference is a local file.
//
//   node check.mjs NODE_MODULES_DIR WORK_DIR
import { execFileSync } from 'node:child_process';
import { copyFileSync, mkdirSync, writeFileSync } from 'node:fs';
import { createRequire } from 'node:module';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const root = resolve(here, '..', '..');
const [modules, work] = process.argv.slice(2).map((p) => resolve(p));
if (!modules || !work) {
  console.error('usage: node check.mjs NODE_MODULES_DIR WORK_DIR');
  process.exit(2);
}
const api = join(root, 'proto', 'openapi.yaml');
const bin = (name) => join(modules, '.bin', name);
const require = createRequire(join(modules, 'noop.js'));
let failed = 0;

async function step(name, fn) {
  try {
    await fn();
    console.log(`ok ${name}`);
  } catch (e) {
    failed++;
    console.log(`not ok ${name}\n${String(e.stdout ?? '') + String(e.stderr ?? '') || e.message}`);
  }
}

await step('swagger-parser validates proto/openapi.yaml', async () => {
  const SwaggerParser = require('@apidevtools/swagger-parser');
  const doc = await SwaggerParser.validate(api, { resolve: { http: false } });
  if (!doc.openapi.startsWith('3.1')) throw new Error(`OpenAPI ${doc.openapi}, not 3.1`);
});

await step('redocly lint (recommended-strict)', () => {
  // The path as .redocly.lint-ignore.yaml names it: relative to this folder.
  execFileSync(bin('redocly'), ['lint', '../../proto/openapi.yaml', '--config', 'redocly.yaml', '--format', 'stylish'],
    { cwd: here, stdio: 'pipe', env: { ...process.env, REDOCLY_TELEMETRY: 'off', REDOCLY_SUPPRESS_UPDATE_NOTICE: 'true' } });
});

mkdirSync(work, { recursive: true });
const types = join(work, 'openapi.d.ts');
await step('openapi-typescript generates the types', () => {
  // From the work folder: the linter's settings here are not its business.
  execFileSync(bin('openapi-typescript'), [api, '-o', types], { cwd: work, stdio: 'pipe' });
});

await step('the generated types compile against the clients (tsc)', () => {
  copyFileSync(join(here, 'types_check.ts'), join(work, 'types_check.ts'));
  copyFileSync(join(root, 'clients', 'js', 'heatgeo.js'), join(work, 'heatgeo.js'));
  copyFileSync(join(root, 'web', 'src', 'api.js'), join(work, 'api.js'));
  const tsconfig = join(work, 'tsconfig.json');
  // The JavaScript is read for its JSDoc types (allowJs), not checked.
  writeFileSync(tsconfig, JSON.stringify({
    compilerOptions: {
      target: 'es2022', module: 'es2022', moduleResolution: 'bundler', lib: ['es2022', 'dom'],
      strict: true, noEmit: true, allowJs: true, checkJs: false,
    },
    files: [join(work, 'types_check.ts')],
  }, null, 2));
  execFileSync(bin('tsc'), ['-p', tsconfig], { stdio: 'pipe' });
});

console.log(`${4 - failed} passed, ${failed} failed`);
process.exit(failed ? 1 : 0);
