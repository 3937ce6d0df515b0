// The heatgeo viewer: upload or pick a mesh, click to place sources, see the
// geodesic distance field the server computes. Rendering with three.js; all
// API calls are in api.js.
import * as THREE from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { acceleratedRaycast, computeBoundsTree, disposeBoundsTree } from 'three-mesh-bvh';
import * as api from './api.js';

const $ = (id) => document.getElementById(id);
const ui = {
  canvas: $('canvas'), file: $('file'), drop: $('drop'), list: $('mesh-list'), refresh: $('refresh'),
  status: $('status'), statusText: document.querySelector('#status .status-text'), progress: $('progress'),
  info: $('mesh-info'), sourceCount: $('source-count'), clear: $('clear'), solveInfo: $('solve-info'),
  spacing: $('spacing'), spacingValue: $('spacing-value'), isolines: $('isolines'),
  legendMax: $('legend-max'), hover: $('hover-distance'), tooltip: $('tooltip'), empty: $('empty'),
  keySection: $('key-section'), keyForm: $('key-form'), key: $('api-key'),
  error: $('error'), errorText: document.querySelector('#error .error-text'), dropzone: $('dropzone'),
  pathInfo: $('path-info'),
};

// ---------------------------------------------------------------- messages

const kFriendly = {
  invalid_input: 'The file could not be read as a mesh',
  invalid_mesh: 'The mesh cannot be used',
  unsupported_format: 'This file format is not supported',
  too_large: 'The mesh is too large for this server',
  out_of_range: 'The request referred to something outside the mesh',
  not_found: 'Not found on the server',
  unauthorized: 'This server needs an API key',
  forbidden: 'This API key may not do that',
  quota_exceeded: "Over this client's quota",
  rate_limited: 'Too many requests from this client',
  concurrency_limit: 'Too many requests from this client at once',
  overloaded: 'The server is busy',
  unavailable: 'The server is not ready',
  solver_failure: 'The server could not prepare this mesh',
};

function describe(err, action) {
  if (err instanceof api.ApiError) {
    if (err.code === 'unreachable') {
      return `${action} failed: cannot reach the heatgeo server at ${location.origin} (${err.message}). ` +
        'Is it running?';
    }
    const head = kFriendly[err.code] ?? `${action} failed (HTTP ${err.status})`;
    const retry = ['overloaded', 'unavailable', 'rate_limited', 'concurrency_limit'].includes(err.code)
      ? ' Try again in a moment.' : '';
    if (err.status === 401) askForKey();
    const hint = err.status === 401 ? (api.hasApiKey() ? ' Check the key under "API key".' : ' Enter one under "API key".') : '';
    return `${head}: ${err.message}.${retry}${hint}`;
  }
  return `${action} failed: ${err?.message ?? err}`;
}

function askForKey() {
  ui.keySection.hidden = false;
  ui.key.focus();
}
ui.keyForm.addEventListener('submit', (e) => {
  e.preventDefault();
  api.setApiKey(ui.key.value);
  ui.key.value = '';
  clearError();
  refreshList();
});

function showError(text) {
  ui.errorText.textContent = text;
  ui.error.hidden = false;
}
function clearError() {
  ui.error.hidden = true;
}
ui.error.querySelector('.dismiss').addEventListener('click', clearError);
window.addEventListener('error', (e) => showError(`Something went wrong in the viewer: ${e.message}`));
window.addEventListener('unhandledrejection', (e) => showError(describe(e.reason, 'An operation')));

function setStatus(state, text, fraction = null) {
  ui.status.hidden = state === 'idle';
  ui.status.dataset.state = state;
  ui.statusText.textContent = text;
  if (fraction === null) ui.progress.removeAttribute('value');  // indeterminate
  else ui.progress.value = fraction;
}

const fmt = (x) => (Number.isFinite(x) ? x.toPrecision(4) : 'unreachable');
const mb = (bytes) =>
  bytes < 1048576 ? Math.max(1, Math.round(bytes / 1024)) + ' KB' : (bytes / 1048576).toFixed(1) + ' MB';

// ---------------------------------------------------------------- rendering

let renderer;
try {
  renderer = new THREE.WebGLRenderer({ canvas: ui.canvas, antialias: true, preserveDrawingBuffer: true });
} catch (e) {
  showError('This browser cannot show the mesh: WebGL is not available (' + e.message + ').');
  throw e;
}
renderer.setPixelRatio(window.devicePixelRatio);
renderer.setClearColor(0xf4f5f7);
const scene = new THREE.Scene();
const camera = new THREE.PerspectiveCamera(40, 1, 0.01, 100);
const controls = new OrbitControls(camera, ui.canvas);
controls.enableDamping = false;
controls.addEventListener('change', requestRender);

// matplotlib's viridis as a polynomial, shared by the mesh and point shaders.
const VIRIDIS = `
    vec3 viridis(float t) {  // polynomial fit of matplotlib's viridis (CC0, mattz)
      const vec3 c0 = vec3(0.2777273272234177, 0.005407344544966578, 0.3340998053353061);
      const vec3 c1 = vec3(0.1050930431085774, 1.404613529898575, 1.384590162594685);
      const vec3 c2 = vec3(-0.3308618287255563, 0.214847559468213, 0.09509516302823659);
      const vec3 c3 = vec3(-4.634230498983486, -5.799100973351585, -19.33244095627987);
      const vec3 c4 = vec3(6.228269936347081, 14.17993336680509, 56.69055260068105);
      const vec3 c5 = vec3(4.776384997670288, -13.74514537774601, -65.35303263337234);
      const vec3 c6 = vec3(-5.435455855934631, 4.645852612178535, 26.3124352495832);
      return c0 + t * (c1 + t * (c2 + t * (c3 + t * (c4 + t * (c5 + t * c6)))));
    }
`;

// One shader: Lambert light from the viewer's upper left (so the mesh is lit
// whichever way it is turned), the colormap of the distance, and isolines
// drawn at constant screen width with fwidth. Distances < 0 mean "no field".
const material = new THREE.ShaderMaterial({
  uniforms: {
    hasField: { value: false }, maxDistance: { value: 1 }, spacing: { value: 0.1 },
    showLines: { value: true },
    // The shader writes sRGB values straight out (viridis is fitted in sRGB), so
    // the base colour is given as is, not converted to linear.
    baseColor: { value: new THREE.Color().setRGB(0.8, 0.805, 0.82, THREE.LinearSRGBColorSpace) },
  },
  side: THREE.DoubleSide,
  vertexShader: `
    attribute float distance;
    varying float vDistance;
    varying vec3 vNormal;
    void main() {
      vDistance = distance;
      vNormal = normalMatrix * normal;
      gl_Position = projectionMatrix * modelViewMatrix * vec4(position, 1.0);
    }`,
  fragmentShader: `
    uniform bool hasField;
    uniform float maxDistance;
    uniform float spacing;
    uniform bool showLines;
    uniform vec3 baseColor;
    varying float vDistance;
    varying vec3 vNormal;
    ${VIRIDIS}    void main() {
      vec3 n = normalize(vNormal);
      if (!gl_FrontFacing) n = -n;
      vec3 l = normalize(vec3(-0.35, 0.55, 1.0));
      float diffuse = max(dot(n, l), 0.0);
      float light = 0.34 + 0.66 * diffuse;
      vec3 color = baseColor;
      if (hasField && vDistance >= 0.0) {
        // Reversed: bright near the sources, where a person looks.
        color = viridis(1.0 - clamp(vDistance / max(maxDistance, 1e-30), 0.0, 1.0));
        if (showLines && spacing > 0.0 && vDistance > 0.5 * spacing) {  // no line at d = 0
          float f = vDistance / spacing;
          float w = max(fwidth(f), 1e-6);
          float line = 1.0 - smoothstep(0.5 * w, 1.5 * w, abs(fract(f + 0.5) - 0.5));
          float lum = dot(color, vec3(0.299, 0.587, 0.114));
          color = mix(color, lum > 0.45 ? vec3(0.1) : vec3(0.92), 0.6 * line);
        }
      }
      gl_FragColor = vec4(color * light, 1.0);
    }`,
});

// Point clouds: round splats of a fixed size in world units (about the mean
// spacing, so neighbours touch), coloured as the mesh is, without lighting
// (a cloud has no normals) or isolines (the field is only at the points).
const pointsMaterial = new THREE.ShaderMaterial({
  uniforms: { ...material.uniforms, splat: { value: 0.01 }, viewHeight: { value: 800 } },
  vertexShader: `
    attribute float distance;
    uniform float splat;
    uniform float viewHeight;
    varying float vDistance;
    void main() {
      vDistance = distance;
      vec4 mv = modelViewMatrix * vec4(position, 1.0);
      gl_Position = projectionMatrix * mv;
      gl_PointSize = max(2.0, splat * projectionMatrix[1][1] * 0.5 * viewHeight / -mv.z);
    }`,
  fragmentShader: `
    uniform bool hasField;
    uniform float maxDistance;
    uniform vec3 baseColor;
    varying float vDistance;
    ${VIRIDIS}
    void main() {
      vec2 c = 2.0 * gl_PointCoord - 1.0;
      if (dot(c, c) > 1.0) discard;
      vec3 color = baseColor * (0.75 + 0.25 * sqrt(1.0 - dot(c, c)));
      if (hasField && vDistance >= 0.0) {
        color = viridis(1.0 - clamp(vDistance / max(maxDistance, 1e-30), 0.0, 1.0));
      }
      gl_FragColor = vec4(color, 1.0);
    }`,
});

let frameRequested = false;
let framesDrawn = 0;  // frames rendered so far (the tests check a field takes one)
let onNextFrame = [];
function requestRender() {
  if (frameRequested) return;
  frameRequested = true;
  requestAnimationFrame(() => {
    frameRequested = false;
    renderer.render(scene, camera);
    framesDrawn++;
    const callbacks = onNextFrame;
    onNextFrame = [];
    for (const cb of callbacks) cb();
  });
}

function resize() {
  const { clientWidth: w, clientHeight: h } = ui.canvas;
  if (w === 0 || h === 0) return;
  renderer.setSize(w, h, false);
  pointsMaterial.uniforms.viewHeight.value = h * renderer.getPixelRatio();  // splats in buffer pixels
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
  requestRender();
}
new ResizeObserver(resize).observe(ui.canvas);

// ---------------------------------------------------------------- state

const state = {
  id: null,        // mesh ID shown
  mesh: null,      // THREE.Mesh
  positions: null, // Float32Array
  indices: null,   // Uint32Array
  field: null,     // Float32Array of distances, or null
  maxDistance: 0,
  sources: [],     // [{face, bary, point: THREE.Vector3}]
  radius: 1,       // bounding sphere radius
  request: 0,      // sequence number of the latest distance request
  fieldVersion: 0, // bumped once a new field is on screen (tests wait on it)
  target: null,    // the Alt-clicked path target {face, bary, point}, or null
  path: null,      // the path on screen: {length, points}, or null
  pathRequest: 0,  // sequence number of the latest path request
};
const markers = new THREE.Group();
scene.add(markers);

function spacingFromSlider() {
  // Logarithmic from radius/200 to radius/2; the default is radius/10.
  const t = Number(ui.spacing.value) / 100;
  return state.radius * Math.pow(10, -2.3 + 2 * t);
}
function updateSpacing() {
  const s = spacingFromSlider();
  material.uniforms.spacing.value = s;
  material.uniforms.showLines.value = ui.isolines.checked;
  ui.spacingValue.textContent = ui.isolines.checked ? s.toPrecision(3) : 'off';
  requestRender();
}
ui.spacing.addEventListener('input', updateSpacing);
ui.isolines.addEventListener('change', updateSpacing);

function showMesh(id, positions, indices, meta) {
  if (state.mesh) {
    scene.remove(state.mesh);
    disposeBoundsTree.call(state.mesh.geometry);
    state.mesh.geometry.dispose();
  }
  const geometry = new THREE.BufferGeometry();
  geometry.setAttribute('position', new THREE.BufferAttribute(positions, 3));
  geometry.setAttribute('distance', new THREE.BufferAttribute(new Float32Array(positions.length / 3).fill(-1), 1));
  const cloud = indices.length === 0;  // a point cloud: no faces
  let mesh;
  if (cloud) {
    geometry.computeBoundingSphere();
    const spacing = meta.report?.spacing?.mean || geometry.boundingSphere.radius / 100;
    pointsMaterial.uniforms.splat.value = 1.5 * spacing;
    mesh = new THREE.Points(geometry, pointsMaterial);
  } else {
    geometry.setIndex(new THREE.BufferAttribute(indices, 1));
    geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    // A BVH for picking: three's own ray cast tests every triangle (seconds a
    // hover on a million faces). Indirect, so the index buffer keeps the
    // server's face order and faceIndex stays the server's face.
    computeBoundsTree.call(geometry, { indirect: true });
    mesh = new THREE.Mesh(geometry, material);
    mesh.raycast = acceleratedRaycast;
  }
  scene.add(mesh);
  Object.assign(state, { id, mesh, positions, indices, cloud, field: null, sources: [], target: null });
  raycaster.params.Points.threshold = cloud ? pointsMaterial.uniforms.splat.value : 1;
  showPath(null);
  material.uniforms.hasField.value = false;
  markers.clear();

  const { center, radius } = geometry.boundingSphere;
  state.radius = radius || 1;
  const distance = state.radius / Math.sin(THREE.MathUtils.degToRad(camera.fov / 2)) * 1.15;
  camera.near = state.radius / 100;
  camera.far = state.radius * 100;
  camera.position.copy(center).add(new THREE.Vector3(0, 0, distance));
  camera.updateProjectionMatrix();
  controls.target.copy(center);
  controls.update();

  ui.empty.hidden = true;
  updateSpacing();
  updateSources();
  showInfo(meta);
  ui.legendMax.textContent = 'max';
  requestRender();
}

function showInfo(meta) {
  const t = meta.report?.topology ?? {};
  const rows = [
    ['ID', `<span class="mono" title="${meta.id}">${meta.id.slice(0, 16)}…</span>`, true],
    ['Vertices', meta.vertices.toLocaleString('en')],
    ['Faces', meta.faces.toLocaleString('en')],
  ];
  if (t.components !== undefined) rows.push(['Parts', t.components]);
  if (t.boundary_loops !== undefined) rows.push(['Holes', t.boundary_loops]);
  if (meta.prepare_ms) rows.push(['Prepared in', `${Math.round(meta.prepare_ms)} ms on the server`, true]);
  ui.info.innerHTML = rows
    .map(([k, v, wide]) => `<dt>${k}</dt><dd${wide ? ' class="wide"' : ''}>${v}</dd>`).join('');
  ui.info.hidden = false;
}

function updateSources() {
  const n = state.sources.length;
  ui.sourceCount.textContent = n === 0 ? 'No sources' : n === 1 ? '1 source' : `${n} sources`;
  ui.clear.disabled = n === 0;
  markers.clear();
  const geometry = new THREE.SphereGeometry(state.radius * 0.018, 16, 12);
  const mat = new THREE.MeshBasicMaterial({ color: 0xe8412c });
  for (const s of state.sources) {
    const m = new THREE.Mesh(geometry, mat);
    m.position.copy(s.point);
    markers.add(m);
  }
  requestRender();
}

// ---------------------------------------------------------------- loading

async function loadMesh(meta, statusPrefix = '') {
  setStatus('loading', `${statusPrefix}Loading the geometry…`);
  const { positions, indices } = await api.getGeometry(meta.id);
  showMesh(meta.id, positions, indices, meta);
  ui.list.value = meta.id;
  setStatus('ready', 'Ready.');
}

async function upload(file) {
  clearError();
  const started = performance.now();
  let timer = null;
  try {
    setStatus('uploading', `Uploading ${file.name} (${mb(file.size)})…`, 0);
    const result = await api.uploadMesh(file, {
      onProgress: (sent, total) =>
        setStatus('uploading', `Uploading ${file.name}: ${Math.round((100 * sent) / total)}% of ${mb(total)}`,
          total ? sent / total : null),
      onSent: () => {
        const tick = () => setStatus('preparing',
          `Preparing on the server (validating, factorizing)… ${((performance.now() - started) / 1000).toFixed(1)} s`);
        tick();
        timer = setInterval(tick, 200);
      },
    });
    clearInterval(timer);
    await loadMesh(result, result.created ? '' : 'Already on the server. ');
    refreshList(result.id);
  } catch (e) {
    clearInterval(timer);
    let text = describe(e, `Uploading ${file.name}`);
    if (e instanceof api.ApiError && e.code === 'unreachable') {
      // The server may have refused the body early (over --max-upload-bytes)
      // and closed the connection before the browser read its answer.
      const alive = await fetch('healthz').then((r) => r.ok, () => false);
      if (alive) {
        text = `Uploading ${file.name} failed: the server closed the connection during the upload. ` +
          `The file (${mb(file.size)}) is probably over the server's upload limit (--max-upload-bytes).`;
      }
    }
    setStatus('error', 'Upload failed.');
    showError(text);
  }
}

async function refreshList(select = null) {
  try {
    const { meshes } = await api.listMeshes();
    meshes.sort((a, b) => (a.created_at < b.created_at ? 1 : -1));
    const current = select ?? ui.list.value;
    ui.list.innerHTML = '<option value="">' +
      (meshes.length ? `Meshes on this server (${meshes.length})…` : 'No meshes on this server yet') + '</option>';
    for (const m of meshes) {
      const o = document.createElement('option');
      o.value = m.id;
      o.textContent = `${m.id.slice(0, 8)} · ${m.vertices.toLocaleString('en')} vertices`;
      o.title = `${m.id}, uploaded ${m.created_at}`;
      ui.list.append(o);
    }
    ui.list.value = meshes.some((m) => m.id === current) ? current : '';
  } catch (e) {
    showError(describe(e, 'Listing the meshes'));
  }
}

ui.list.addEventListener('change', async () => {
  const id = ui.list.value;
  if (!id) return;
  clearError();
  try {
    await loadMesh(await api.getMesh(id));
  } catch (e) {
    setStatus('error', 'Loading failed.');
    showError(describe(e, 'Loading the mesh'));
  }
});
ui.refresh.addEventListener('click', () => refreshList());
ui.file.addEventListener('change', () => {
  const file = ui.file.files[0];
  ui.file.value = '';  // choosing the same file again still fires
  if (file) upload(file);
});

// Dropping a file anywhere on the page uploads it.
let dragDepth = 0;
window.addEventListener('dragenter', (e) => {
  if (![...e.dataTransfer.types].includes('Files')) return;
  dragDepth++;
  ui.dropzone.hidden = false;
});
window.addEventListener('dragleave', () => {
  if (--dragDepth <= 0) { dragDepth = 0; ui.dropzone.hidden = true; }
});
window.addEventListener('dragover', (e) => e.preventDefault());
window.addEventListener('drop', (e) => {
  e.preventDefault();
  dragDepth = 0;
  ui.dropzone.hidden = true;
  const file = e.dataTransfer.files[0];
  if (file) upload(file);
});

// ---------------------------------------------------------------- picking

const raycaster = new THREE.Raycaster();
raycaster.firstHitOnly = true;  // the BVH stops at the nearest hit
const triangle = new THREE.Triangle();
const bary = new THREE.Vector3();

// The surface point under a pixel: face index (the server's), barycentric
// weights (clamped to >= 0: the API refuses negative ones, and a hit on an
// edge can round to -1e-8), and the 3D point.
function pick(clientX, clientY) {
  if (!state.mesh) return null;
  const rect = ui.canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2(((clientX - rect.left) / rect.width) * 2 - 1,
    -((clientY - rect.top) / rect.height) * 2 + 1);
  raycaster.setFromCamera(ndc, camera);
  const hit = raycaster.intersectObject(state.mesh, false)[0];
  if (!hit) return null;
  if (state.cloud) {  // the nearest point along the ray: a point index source
    const v = hit.index;
    return { vertex: v, point: new THREE.Vector3().fromArray(state.positions, 3 * v) };
  }
  const f = hit.faceIndex;
  const p = state.positions;
  const [a, b, c] = [state.indices[3 * f], state.indices[3 * f + 1], state.indices[3 * f + 2]];
  triangle.a.fromArray(p, 3 * a);
  triangle.b.fromArray(p, 3 * b);
  triangle.c.fromArray(p, 3 * c);
  triangle.getBarycoord(hit.point, bary);
  const w = [Math.max(bary.x, 0), Math.max(bary.y, 0), Math.max(bary.z, 0)];
  const sum = w[0] + w[1] + w[2] || 1;
  return { face: f, bary: w.map((x) => x / sum), vertices: [a, b, c], point: hit.point.clone() };
}

async function solve() {
  if (!state.id) return;
  const seq = ++state.request;
  const id = state.id;
  if (state.sources.length === 0) {
    state.field = null;
    material.uniforms.hasField.value = false;
    ui.solveInfo.textContent = '';
    ui.legendMax.textContent = 'max';
    requestRender();
    return;
  }
  ui.solveInfo.textContent = 'Solving…';
  try {
    const sources = state.sources.map(({ vertex, face, bary: b }) =>
      (vertex !== undefined ? vertex : { face, bary: b }));
    const t0 = performance.now();
    const { field, max, solveMs } = await api.distanceField(id, sources);
    if (seq !== state.request || id !== state.id) return;  // a newer request is under way
    const attribute = state.mesh.geometry.getAttribute('distance');
    for (let i = 0; i < field.length; i++) attribute.array[i] = Number.isFinite(field[i]) ? field[i] : -1;
    attribute.needsUpdate = true;
    state.field = field;
    state.maxDistance = max;
    material.uniforms.hasField.value = true;
    material.uniforms.maxDistance.value = max;
    ui.legendMax.textContent = fmt(max);
    const arrivedAt = framesDrawn;
    onNextFrame.push(() => {
      state.fieldVersion++;
      document.body.dataset.fieldVersion = String(state.fieldVersion);
      document.body.dataset.fieldFrames = String(framesDrawn - arrivedAt);
    });
    requestRender();
    ui.solveInfo.textContent = `Solved in ${solveMs.toFixed(1)} ms on the server, ` +
      `${Math.round(performance.now() - t0)} ms round trip (${mb(field.byteLength)} float32).`;
    refreshHover();
  } catch (e) {
    if (seq !== state.request) return;
    ui.solveInfo.textContent = '';
    showError(describe(e, 'Computing distances'));
  }
}

ui.clear.addEventListener('click', () => {
  state.sources = [];
  updateSources();
  solve();
  tracePath();
});

// ---------------------------------------------------------------- paths

const pathLine = new THREE.Line(new THREE.BufferGeometry(),
  new THREE.LineBasicMaterial({ color: 0xffffff, depthTest: true }));
pathLine.renderOrder = 1;
scene.add(pathLine);

// Draws `path` ({length, points} from the API, or null) as a line lifted a
// little off the surface along the interpolated vertex normals, so that the
// surface does not hide it, and shows its length.
function showPath(path, text = 'No path') {
  state.path = path;
  const normals = state.mesh?.geometry.getAttribute('normal');
  const lift = state.radius * 0.004;
  const xyz = [];
  for (const p of path?.points ?? []) {
    const n = new THREE.Vector3();
    for (let k = 0; k < 3; k++) {
      const v = state.indices[3 * p.face + k];
      n.x += p.bary[k] * normals.getX(v);
      n.y += p.bary[k] * normals.getY(v);
      n.z += p.bary[k] * normals.getZ(v);
    }
    n.normalize().multiplyScalar(lift);
    xyz.push(p.xyz[0] + n.x, p.xyz[1] + n.y, p.xyz[2] + n.z);
  }
  pathLine.geometry.dispose();
  pathLine.geometry = new THREE.BufferGeometry();
  pathLine.geometry.setAttribute('position', new THREE.Float32BufferAttribute(xyz, 3));
  ui.pathInfo.textContent = path ? `Path length ${fmt(path.length)} (${path.points.length} points)` : text;
  if (path) ui.pathInfo.dataset.length = String(path.length);
  else delete ui.pathInfo.dataset.length;
  requestRender();
}

// The path from the first source to the Alt-clicked target.
async function tracePath() {
  const seq = ++state.pathRequest;
  if (!state.id || !state.target) return showPath(null);
  if (state.sources.length === 0) return showPath(null, 'Place a source first');
  const id = state.id;
  const strip = ({ face, bary: b }) => ({ face, bary: b });
  ui.pathInfo.textContent = 'Tracing…';
  try {
    const [path] = await api.paths(id, strip(state.sources[0]), [strip(state.target)]);
    if (seq !== state.pathRequest || id !== state.id) return;  // overtaken
    showPath(path, 'The target is not reachable from the source');
    document.body.dataset.pathVersion = String(seq);
  } catch (e) {
    if (seq !== state.pathRequest) return;
    showPath(null);
    showError(describe(e, 'Tracing the path'));
  }
}

let down = null;
ui.canvas.addEventListener('pointerdown', (e) => {
  down = { x: e.clientX, y: e.clientY, t: performance.now() };
});
ui.canvas.addEventListener('pointerup', (e) => {
  if (!down || e.button !== 0) return;
  const moved = Math.hypot(e.clientX - down.x, e.clientY - down.y);
  down = null;
  if (moved > 4) return;  // that was an orbit drag, not a click
  const hit = pick(e.clientX, e.clientY);
  if (!hit) return;
  clearError();
  if (e.altKey) {
    // Paths run on a triangle mesh's faces; a cloud has none.
    if (state.cloud) return showError('Geodesic paths need a triangle mesh; this is a point cloud.');
    state.target = hit;
    tracePath();
    return;
  }
  if (e.shiftKey) state.sources.push(hit);
  else state.sources = [hit];
  updateSources();
  solve();
  if (state.target) tracePath();
});

// Hover: at most one pick per frame.
let hoverAt = null;
let hoverQueued = false;
function refreshHover() {
  if (!hoverAt || hoverQueued) return;
  hoverQueued = true;
  requestAnimationFrame(() => {
    hoverQueued = false;
    const hit = pick(hoverAt.x, hoverAt.y);
    if (!hit || !state.field) {
      ui.tooltip.hidden = true;
      ui.hover.textContent = '–';
      delete ui.hover.dataset.face;
      return;
    }
    // The field is linear on each triangle: what the API's targets return.
    let d = 0;
    if (hit.vertex !== undefined) {
      d = state.field[hit.vertex];
      ui.hover.dataset.vertex = String(hit.vertex);
    } else {
      for (let k = 0; k < 3; k++) {
        if (hit.bary[k] === 0) continue;
        d += hit.bary[k] * state.field[hit.vertices[k]];
      }
      ui.hover.dataset.face = String(hit.face);
      ui.hover.dataset.bary = hit.bary.join(',');
    }
    ui.hover.textContent = fmt(d);
    const rect = ui.canvas.getBoundingClientRect();
    ui.tooltip.textContent = fmt(d);
    ui.tooltip.style.left = `${hoverAt.x - rect.left}px`;
    ui.tooltip.style.top = `${hoverAt.y - rect.top}px`;
    ui.tooltip.hidden = false;
  });
}
ui.canvas.addEventListener('pointermove', (e) => {
  hoverAt = { x: e.clientX, y: e.clientY };
  if (e.buttons === 0) refreshHover();
});
ui.canvas.addEventListener('pointerleave', () => {
  hoverAt = null;
  ui.tooltip.hidden = true;
});

// ---------------------------------------------------------------- start

window.heatgeoViewer = { camera, controls, state, scene };
if (api.hasApiKey()) ui.keySection.hidden = false;
updateSpacing();
resize();
refreshList();
