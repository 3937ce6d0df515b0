// Validates Kubernetes objects against the API schemas of the pinned
// kubernetes-models package (package-lock.json beside this file), offline.
//   node validate.mjs --modules DIR/node_modules < objects.json
// objects.json: a JSON array of objects (the rendered manifests). Prints one
// line per problem and exits 1 if there is any. Two checks per object: the
// package's JSON-schema validation (types, enums, required fields, formats),
// and a strict check that every field name exists in the API type, as
// `kubectl apply --validate=strict` would (the package's schemas allow
// unknown fields, so a misspelt field would otherwise pass).
import fs from "node:fs";
import path from "node:path";
import { pathToFileURL } from "node:url";

const modules = process.argv[process.argv.indexOf("--modules") + 1];
const roots = [path.join(modules, "kubernetes-models"),
               path.join(modules, "@kubernetes-models", "apimachinery")];

// {interface name: {field: {type, container: "object" | "array" | "map"}}},
// from the package's TypeScript declarations: each file declares one
// interface (fields at four spaces of indentation) and exports it under its
// API name, e.g. `export type { IContainer as IIoK8sApiCoreV1Container }`.
function readTypes() {
  const types = {};
  const walk = (dir) => {
    for (const e of fs.readdirSync(dir, { withFileTypes: true })) {
      const p = path.join(dir, e.name);
      if (e.isDirectory() && e.name !== "node_modules") walk(p);
      else if (e.name.endsWith(".d.ts")) readFile(fs.readFileSync(p, "utf8"));
    }
  };
  const readFile = (text) => {
    const alias = {};
    for (const m of text.matchAll(/export type \{([^}]*)\}/g))
      for (const pair of m[1].split(","))
        { const [a, b] = pair.trim().split(/\s+as\s+/); if (b) alias[a] = b; }
    for (const m of text.matchAll(/^export interface (\w+)[^{]*\{\n([\s\S]*?)^\}/gm)) {
      const fields = {};
      const lines = m[2].split("\n");
      lines.forEach((line, i) => {
        const f = line.match(/^ {4}"([^"]+)"\??: (.*)$/);
        if (!f) return;
        let t = f[2], container = "object";
        if (t === "{") { t = lines[i + 1]; container = "map"; }
        else if (t.startsWith("Array<")) container = "array";
        const ref = t.match(/\bI(?:Io|Com)\w+/);
        fields[f[1]] = { type: ref ? ref[0] : null, container };
      });
      types[alias[m[1]] || m[1]] = fields;
    }
  };
  roots.forEach(walk);
  return types;
}

function strict(types, typeName, value, where, problems) {
  const fields = types[typeName];
  if (!fields || value === null || typeof value !== "object" || Array.isArray(value)) return;
  for (const [key, v] of Object.entries(value)) {
    const f = fields[key];
    if (!f) { problems.push(`${where}.${key}: unknown field of ${typeName}`); continue; }
    if (!f.type) continue;
    if (f.container === "array" && Array.isArray(v))
      v.forEach((x, i) => strict(types, f.type, x, `${where}.${key}[${i}]`, problems));
    else if (f.container === "map" && v && typeof v === "object")
      for (const [k, x] of Object.entries(v)) strict(types, f.type, x, `${where}.${key}.${k}`, problems);
    else strict(types, f.type, v, `${where}.${key}`, problems);
  }
}

const objects = JSON.parse(fs.readFileSync(0, "utf8"));
const types = readTypes();
const problems = [];
for (const obj of objects) {
  const where = `${obj.kind}/${obj.metadata?.name}`;
  const file = path.join(roots[0], obj.apiVersion, `${obj.kind}.js`);
  if (!fs.existsSync(file)) { problems.push(`${where}: no schema for ${obj.apiVersion} ${obj.kind}`); continue; }
  const Model = (await import(pathToFileURL(file)))[obj.kind];
  try { new Model(obj).validate(); } catch (e) { problems.push(`${where}: ${e.message}`); }
  const dts = fs.readFileSync(file.replace(/\.js$/, ".d.ts"), "utf8");
  const root = dts.match(new RegExp(`I${obj.kind} as (\\w+)`));
  if (!root || !types[root[1]]) { problems.push(`${where}: no field list for ${obj.kind}`); continue; }
  strict(types, root[1], obj, where, problems);
}
for (const p of problems) console.log(p);
console.log(`${objects.length} objects, ${problems.length} problems`);
process.exit(problems.length ? 1 : 0);
