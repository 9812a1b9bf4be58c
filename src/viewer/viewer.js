// The report's 3D viewer. The page holds only window.FACEFIT_SCENE (scene version 1) and this
// script, which builds everything else: styles, canvas, side panel and window.facefitViewer, the
// small API that tests and scripts drive. It must work from file:// with no network, so it loads
// nothing but what is in the page (and the colour bar's relative <img>).
import {
  Box3,
  BufferAttribute,
  BufferGeometry,
  Color,
  DirectionalLight,
  DoubleSide,
  HemisphereLight,
  LinearSRGBColorSpace,
  Matrix4,
  Mesh,
  MeshLambertMaterial,
  Object3D,
  PerspectiveCamera,
  Points,
  PointsMaterial,
  Scene,
  Sphere,
  Texture,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';

const SCENE_VERSION = 1;
// As the report's PNGs, so the two look alike: white background and the C++ rasterizer's
// Lambert terms, albedo * (0.25 + 0.75 * max(0, n . l)) with a headlight.
const BACKGROUND = new Color(1, 1, 1);
const AMBIENT = 0.25;
const DIFFUSE = 0.75;
// Brighter from above than below, averaging AMBIENT, so shapes read better than under flat light.
const SKY_GROUND_RATIO = 0.3 / 0.2;
const LAYER_ID = /^[a-z0-9_]+$/;
// View names go into element ids that tests select as plain CSS ids. Morph names come from the
// user's files, so any non-empty name is taken (its id may then need CSS escaping).
const PLAIN_NAME = /^[A-Za-z0-9_-]+$/;
// morphBox's share of a target's largest offset that marks a vertex as moved by it.
const MORPH_BOX_SHARE = 0.25;

// A failure explained to the reader (a malformed scene, no WebGL), as opposed to a bug.
class ViewerError extends Error {}

const STYLE = `
html, body { margin: 0; height: 100%; overflow: hidden; background: #fff; }
body { font: 13px/1.4 system-ui, sans-serif; color: #222; }
#facefit-canvas { position: fixed; left: 0; top: 0; display: block; touch-action: none; }
#facefit-panel { position: fixed; left: 8px; top: 8px; width: 250px; max-height: calc(100% - 16px);
  overflow: auto; box-sizing: border-box; padding: 8px 10px; background: rgba(255,255,255,0.92);
  border: 1px solid #ccc; border-radius: 6px; }
#facefit-panel h1 { font-size: 15px; margin: 0 0 6px 0; }
#facefit-panel h2 { font-size: 12px; margin: 10px 0 4px 0; text-transform: uppercase; color: #555; }
#facefit-panel .layer { margin: 0 0 8px 0; }
#facefit-panel .row { display: flex; align-items: center; gap: 6px; }
#facefit-panel .row input[type=range] { flex: 1; min-width: 0; }
#facefit-panel .small { font-size: 11px; color: #555; }
#facefit-panel button { margin: 0 4px 4px 0; font: inherit; }
#facefit-panel ul { margin: 0; padding-left: 16px; }
#facefit-panel figure { margin: 8px 0 0 0; }
#facefit-panel figure img { max-width: 100%; display: block; }
#facefit-errors { color: #a00; font-weight: bold; white-space: pre-wrap; margin: 0 0 6px 0; }
`;

const api = {
  ready: false,
  readyMs: null,
  frames: 0,
  errors: [],
  renderNow: () => viewer && renderNow(),
  camera: () => viewer && cameraState(),
  screenBox: (layerId) => viewer && screenBox(layerById(layerId), null),
  morphBox: (layerId, morphName) => {
    const layer = viewer && layerById(layerId);
    const morph = layer && layer.morphs.find((m) => m.name === morphName);
    return morph ? screenBox(layer, movedVertices(morph)) : null;
  },
};
window.facefitViewer = api;

let viewer = null; // Set once the renderer, camera and layers exist.
let errorBox = null;

function reportError(message) {
  api.errors.push(message);
  console.error(`facefit viewer: ${message}`);
  if (errorBox) {
    errorBox.hidden = false;
    errorBox.textContent = api.errors.join('\n');
  }
}

window.addEventListener('error', (event) => reportError(`script error: ${event.message}`));
window.addEventListener('unhandledrejection', (event) =>
  reportError(`script error: ${event.reason}`),
);

function element(tag, props = {}, children = []) {
  const node = document.createElement(tag);
  Object.assign(node, props);
  node.append(...children);
  return node;
}

// ---- Scene decoding and checks ----

function need(condition, message) {
  if (!condition) throw new ViewerError(message);
}

function isVector3(value) {
  return Array.isArray(value) && value.length === 3 && value.every(Number.isFinite);
}

function decodeBase64(text, what) {
  need(typeof text === 'string', `${what}: expected a base64 string`);
  let binary;
  try {
    binary = atob(text);
  } catch {
    throw new ViewerError(`${what}: not valid base64`);
  }
  const bytes = new Uint8Array(binary.length);
  for (let i = 0; i < binary.length; i++) bytes[i] = binary.charCodeAt(i);
  return bytes;
}

// Typed arrays read the platform's byte order, which is little-endian on every browser platform,
// as the scene's arrays are.
function decodeFloats(text, what, count) {
  const bytes = decodeBase64(text, what);
  need(bytes.length % 4 === 0, `${what}: ${bytes.length} bytes is not a whole number of float32`);
  const values = new Float32Array(bytes.buffer);
  if (count !== undefined) {
    need(values.length === count, `${what}: ${values.length} floats, expected ${count}`);
  }
  need(values.every(Number.isFinite), `${what}: has non-finite values`);
  return values;
}

function decodePositions(text, what) {
  const values = decodeFloats(text, what);
  need(
    values.length > 0 && values.length % 3 === 0,
    `${what}: ${values.length} floats is not a positive multiple of 3`,
  );
  return values;
}

function checkScene(scene) {
  need(
    scene && typeof scene === 'object',
    'window.FACEFIT_SCENE is missing: the page has no scene',
  );
  need(
    scene.version === SCENE_VERSION,
    `scene version ${scene.version}: this viewer reads version ${SCENE_VERSION}`,
  );
  need(
    Array.isArray(scene.views) && scene.views.length > 0,
    'scene.views: expected at least one view',
  );
  const viewNames = new Set();
  for (const view of scene.views) {
    const what = `view ${JSON.stringify(view && view.name)}`;
    need(view && PLAIN_NAME.test(view.name) && view.name !== 'reset', `${what}: bad name`);
    need(!viewNames.has(view.name), `${what}: name used twice`);
    viewNames.add(view.name);
    need(
      isVector3(view.eye) && isVector3(view.target) && isVector3(view.up),
      `${what}: eye, target and up must be [x, y, z]`,
    );
    need(
      Number.isFinite(view.fov_deg) && view.fov_deg > 0 && view.fov_deg < 180,
      `${what}: fov_deg must be in (0, 180)`,
    );
  }
  need(Array.isArray(scene.layers), 'scene.layers: expected an array');
  need(
    scene.notes === undefined ||
      (Array.isArray(scene.notes) && scene.notes.every((n) => typeof n === 'string')),
    'scene.notes: expected an array of strings',
  );
  const ids = scene.layers.map((layer) => layer && layer.id);
  if (scene.colorbar !== undefined) {
    need(
      typeof scene.colorbar.image === 'string' && ids.includes(scene.colorbar.layer),
      'scene.colorbar: needs an image and the id of one of the layers',
    );
  }
}

function checkLayerCommon(spec, seenIds) {
  need(spec && typeof spec === 'object', 'a layer is not an object');
  need(
    typeof spec.id === 'string' && LAYER_ID.test(spec.id),
    `layer id ${JSON.stringify(spec.id)}: expected [a-z0-9_]+`,
  );
  need(!seenIds.has(spec.id), `layer id "${spec.id}" is used twice`);
  seenIds.add(spec.id);
  need(
    spec.kind === 'mesh' || spec.kind === 'points',
    `layer "${spec.id}": kind ${JSON.stringify(spec.kind)}, expected "mesh" or "points"`,
  );
  need(
    Number.isFinite(spec.opacity) && spec.opacity >= 0 && spec.opacity <= 1,
    `layer "${spec.id}": opacity must be in [0, 1]`,
  );
  need(isVector3(spec.color), `layer "${spec.id}": color must be [r, g, b]`);
}

// ---- Geometry ----

// Smooth, area-weighted vertex normals of the triangles `index` over `positions`, into `out`.
function computeNormals(positions, index, out) {
  out.fill(0);
  for (let t = 0; t < index.length; t += 3) {
    const a = 3 * index[t];
    const b = 3 * index[t + 1];
    const c = 3 * index[t + 2];
    const ux = positions[b] - positions[a];
    const uy = positions[b + 1] - positions[a + 1];
    const uz = positions[b + 2] - positions[a + 2];
    const vx = positions[c] - positions[a];
    const vy = positions[c + 1] - positions[a + 1];
    const vz = positions[c + 2] - positions[a + 2];
    const nx = uy * vz - uz * vy;
    const ny = uz * vx - ux * vz;
    const nz = ux * vy - uy * vx;
    for (const k of [a, b, c]) {
      out[k] += nx;
      out[k + 1] += ny;
      out[k + 2] += nz;
    }
  }
  for (let i = 0; i < out.length; i += 3) {
    const length = Math.hypot(out[i], out[i + 1], out[i + 2]);
    if (length > 0) {
      out[i] /= length;
      out[i + 1] /= length;
      out[i + 2] /= length;
    }
  }
}

const scratchPoint = new Vector3();

// Grows `box` by `positions`, or by `positions` + `offsets` (a morph target at weight 1).
function growBounds(box, positions, offsets) {
  for (let i = 0; i < positions.length; i += 3) {
    scratchPoint.set(positions[i], positions[i + 1], positions[i + 2]);
    if (offsets) {
      scratchPoint.x += offsets[i];
      scratchPoint.y += offsets[i + 1];
      scratchPoint.z += offsets[i + 2];
    }
    box.expandByPoint(scratchPoint);
  }
}

async function loadTexture(dataUrl, what) {
  need(
    typeof dataUrl === 'string' && /^data:image\/(png|jpeg);base64,/.test(dataUrl),
    `${what}: expected a data:image/png or data:image/jpeg base64 URL`,
  );
  const image = new Image();
  image.src = dataUrl;
  try {
    await image.decode();
  } catch {
    throw new ViewerError(`${what}: the image does not decode`);
  }
  const texture = new Texture(image);
  texture.anisotropy = viewer.renderer.capabilities.getMaxAnisotropy();
  texture.needsUpdate = true;
  return texture;
}

async function buildMeshLayer(spec, layer) {
  const positions = decodePositions(spec.positions, `layer "${spec.id}" positions`);
  const vertexCount = positions.length / 3;
  const indexBytes = decodeBase64(spec.indices, `layer "${spec.id}" indices`);
  need(
    indexBytes.length > 0 && indexBytes.length % 12 === 0,
    `layer "${spec.id}" indices: ${indexBytes.length} bytes is not a positive number of uint32 triangles`,
  );
  const index = new Uint32Array(indexBytes.buffer);
  need(
    index.every((i) => i < vertexCount),
    `layer "${spec.id}" indices: a vertex index is >= the ${vertexCount} vertices`,
  );

  const geometry = new BufferGeometry();
  geometry.setIndex(new BufferAttribute(index, 1));
  // A copy: sequence frames overwrite the drawn positions, the layer keeps its own.
  geometry.setAttribute('position', new BufferAttribute(positions.slice(), 3));
  geometry.setAttribute('normal', new BufferAttribute(new Float32Array(positions.length), 3));
  // Polygon offset pushes surfaces back a little so points lying on them stay visible.
  const material = new MeshLambertMaterial({
    side: DoubleSide,
    polygonOffset: true,
    polygonOffsetFactor: 1,
    polygonOffsetUnits: 1,
  });
  if (spec.uvs !== undefined || spec.texture !== undefined) {
    const uvs = decodeFloats(spec.uvs, `layer "${spec.id}" uvs`, 2 * vertexCount);
    geometry.setAttribute('uv', new BufferAttribute(uvs, 2));
    // Left in no colour space, like the vertex colours below: see the renderer's set-up.
    material.map = await loadTexture(spec.texture, `layer "${spec.id}" texture`);
  } else if (spec.colors !== undefined) {
    const colors = decodeBase64(spec.colors, `layer "${spec.id}" colors`);
    need(
      colors.length === positions.length,
      `layer "${spec.id}" colors: ${colors.length} bytes, expected ${positions.length}`,
    );
    geometry.setAttribute('color', new BufferAttribute(colors, 3, true));
    material.vertexColors = true;
  } else {
    material.color.setRGB(...spec.color);
  }

  layer.positions = positions;
  layer.index = index;
  layer.morphs = [];
  if (spec.morphs !== undefined) {
    need(Array.isArray(spec.morphs), `layer "${spec.id}" morphs: expected an array`);
    for (const target of spec.morphs) {
      const name = target && target.name;
      need(
        typeof name === 'string' && name !== '',
        `layer "${spec.id}": morph name ${JSON.stringify(name)}, expected a non-empty string`,
      );
      need(
        !layer.morphs.some((m) => m.name === name),
        `layer "${spec.id}": morph "${name}" given twice`,
      );
      const offsets = decodeFloats(
        target.offsets,
        `layer "${spec.id}" morph "${name}"`,
        positions.length,
      );
      layer.morphs.push({ name, offsets, moved: null });
    }
    if (layer.morphs.length > 0) {
      geometry.morphAttributes.position = layer.morphs.map(
        (m) => new BufferAttribute(m.offsets, 3),
      );
      geometry.morphTargetsRelative = true;
    }
  }
  layer.frames = null;
  if (spec.frames !== undefined) {
    const frames = spec.frames;
    const what = `layer "${spec.id}" frames`;
    need(frames && Number.isFinite(frames.fps) && frames.fps > 0, `${what}: fps must be > 0`);
    need(Array.isArray(frames.positions) && frames.positions.length > 0, `${what}: no positions`);
    need(
      frames.labels === undefined ||
        (Array.isArray(frames.labels) && frames.labels.length === frames.positions.length),
      `${what}: one label per frame`,
    );
    layer.frames = {
      fps: frames.fps,
      positions: frames.positions.map((text, k) =>
        decodeFloats(text, `${what} ${k}`, positions.length),
      ),
      labels: frames.labels || null,
    };
    layer.frame = 0;
    layer.playing = null;
  }
  // The mesh changes shape on the CPU side (frames) and the GPU side (morphs), so its geometry's
  // bounding sphere goes stale; the scene's bounds below take every shape into account.
  const mesh = new Mesh(geometry, material);
  mesh.frustumCulled = false;
  layer.current = positions;
  layer.scratch = layer.morphs.length > 0 ? new Float32Array(positions.length) : null;
  return mesh;
}

function buildPointsLayer(spec, layer) {
  need(Number.isFinite(spec.size) && spec.size > 0, `layer "${spec.id}": size must be > 0`);
  const positions = decodePositions(spec.positions, `layer "${spec.id}" positions`);
  const geometry = new BufferGeometry();
  geometry.setAttribute('position', new BufferAttribute(positions, 3));
  // Without attenuation three.js scales size by the pixel ratio: CSS pixels, as specified.
  const material = new PointsMaterial({ size: spec.size, sizeAttenuation: false });
  material.color.setRGB(...spec.color);
  layer.positions = positions;
  layer.current = positions;
  layer.morphs = [];
  layer.frames = null;
  return new Points(geometry, material);
}

async function buildLayer(spec, order) {
  const layer = { id: spec.id, name: String(spec.name ?? spec.id), spec, ui: {} };
  const object =
    spec.kind === 'mesh' ? await buildMeshLayer(spec, layer) : buildPointsLayer(spec, layer);
  object.renderOrder = order;
  object.visible = spec.visible !== false;
  layer.object = object;
  setOpacity(layer, spec.opacity);
  if (layer.index) updateShape(layer);
  return layer;
}

function layerBounds(layer) {
  const box = new Box3();
  growBounds(box, layer.positions);
  for (const morph of layer.morphs) growBounds(box, layer.positions, morph.offsets);
  if (layer.frames) for (const frame of layer.frames.positions) growBounds(box, frame);
  return box;
}

// ---- Layer state ----

function layerById(id) {
  return viewer.layers.find((layer) => layer.id === id) || null;
}

// Brings the drawn shape in line with the layer's frame and morph weights: the frame's positions
// go to the GPU (which adds the morphs itself); normals come from the blended shape on the CPU.
function updateShape(layer) {
  const geometry = layer.object.geometry;
  const base = layer.frames ? layer.frames.positions[layer.frame] : layer.positions;
  if (layer.frames) {
    geometry.attributes.position.array.set(base);
    geometry.attributes.position.needsUpdate = true;
  }
  const weights = layer.object.morphTargetInfluences || [];
  let current = base;
  if (weights.some((w) => w !== 0)) {
    current = layer.scratch;
    current.set(base);
    layer.morphs.forEach((morph, m) => {
      const w = weights[m];
      if (w === 0) return;
      for (let i = 0; i < current.length; i++) current[i] += w * morph.offsets[i];
    });
  }
  layer.current = current;
  computeNormals(current, layer.index, geometry.attributes.normal.array);
  geometry.attributes.normal.needsUpdate = true;
}

function setOpacity(layer, opacity) {
  const material = layer.object.material;
  const transparent = opacity < 1;
  material.opacity = opacity;
  if (material.transparent !== transparent) {
    material.transparent = transparent;
    material.depthWrite = !transparent;
    material.needsUpdate = true;
  }
}

function setVisible(layer, visible) {
  layer.object.visible = visible;
  layer.ui.visible.checked = visible;
  updateColorbar();
}

function updateColorbar() {
  const { colorbar } = viewer;
  if (!colorbar) return;
  const layer = layerById(colorbar.layer);
  colorbar.figure.hidden = !(layer && layer.object.visible);
}

function setFrame(layer, frame) {
  layer.frame = frame;
  updateShape(layer);
  const { labels, positions } = layer.frames;
  layer.ui.frame.value = String(frame);
  layer.ui.label.textContent =
    `frame ${frame + 1} / ${positions.length}` + (labels ? ` (${labels[frame]})` : '');
}

function setPlaying(layer, playing) {
  layer.playing = playing ? { startMs: performance.now(), startFrame: layer.frame } : null;
  layer.ui.play.textContent = playing ? 'Pause' : 'Play';
}

// Real-time playback: the frame is whatever the clock says, so slow renders skip frames.
function advanceSequences(nowMs) {
  let playing = false;
  for (const layer of viewer.layers) {
    if (!layer.playing) continue;
    playing = true;
    const { startMs, startFrame } = layer.playing;
    const count = layer.frames.positions.length;
    const elapsed = Math.max(0, Math.floor(((nowMs - startMs) * layer.frames.fps) / 1000));
    const frame = (startFrame + elapsed) % count;
    if (frame !== layer.frame) setFrame(layer, frame);
  }
  return playing;
}

// Vertices whose offset in `morph` exceeds MORPH_BOX_SHARE of its largest one.
function movedVertices(morph) {
  if (!morph.moved) {
    const lengths = [];
    for (let i = 0; i < morph.offsets.length; i += 3) {
      lengths.push(Math.hypot(morph.offsets[i], morph.offsets[i + 1], morph.offsets[i + 2]));
    }
    const threshold = MORPH_BOX_SHARE * Math.max(0, ...lengths);
    morph.moved = [];
    lengths.forEach((length, v) => {
      if (length > threshold) morph.moved.push(v);
    });
  }
  return morph.moved;
}

// ---- Camera, rendering, API ----

function cameraState() {
  const { camera, controls } = viewer;
  return {
    position: camera.position.toArray(),
    target: controls.target.toArray(),
    up: camera.up.toArray(),
  };
}

// Canvas-pixel box (origin top left) of the layer's current vertices (all, or those listed in
// `vertices`) as the camera projects them, clipped to the canvas; null when none is in view.
function screenBox(layer, vertices) {
  if (!layer) return null;
  const { camera, canvas } = viewer;
  updateClipPlanes();
  camera.updateMatrixWorld();
  const m = new Matrix4().multiplyMatrices(
    camera.projectionMatrix,
    camera.matrixWorldInverse,
  ).elements;
  const p = layer.current;
  const count = vertices ? vertices.length : p.length / 3;
  let x0 = Infinity;
  let y0 = Infinity;
  let x1 = -Infinity;
  let y1 = -Infinity;
  for (let j = 0; j < count; j++) {
    const i = 3 * (vertices ? vertices[j] : j);
    const w = m[3] * p[i] + m[7] * p[i + 1] + m[11] * p[i + 2] + m[15];
    if (w <= camera.near) continue; // Behind the camera or in front of the near plane.
    const x = (m[0] * p[i] + m[4] * p[i + 1] + m[8] * p[i + 2] + m[12]) / w;
    const y = (m[1] * p[i] + m[5] * p[i + 1] + m[9] * p[i + 2] + m[13]) / w;
    x0 = Math.min(x0, x);
    x1 = Math.max(x1, x);
    y0 = Math.min(y0, y);
    y1 = Math.max(y1, y);
  }
  const { width, height } = canvas;
  const box = {
    x0: Math.max(0, ((x0 + 1) / 2) * width),
    y0: Math.max(0, ((1 - y1) / 2) * height),
    x1: Math.min(width, ((x1 + 1) / 2) * width),
    y1: Math.min(height, ((1 - y0) / 2) * height),
  };
  return box.x0 < box.x1 && box.y0 < box.y1 ? box : null;
}

// Near and far from the scene's bounding sphere as seen from where the camera is now, so
// orbiting and zooming never clip the scene.
function updateClipPlanes() {
  const { camera, bounds } = viewer;
  const distance = camera.position.distanceTo(bounds.center);
  const radius = Math.max(bounds.radius, 1e-6);
  camera.near = Math.max(distance - 1.1 * radius, 1e-3 * radius);
  camera.far = distance + 1.1 * radius;
  camera.updateProjectionMatrix();
}

function renderNow() {
  updateClipPlanes();
  viewer.renderer.render(viewer.scene, viewer.camera);
  api.frames += 1;
}

let renderPending = false;

function requestRender() {
  if (renderPending || !viewer) return;
  renderPending = true;
  requestAnimationFrame((nowMs) => {
    renderPending = false;
    const playing = advanceSequences(nowMs);
    renderNow();
    if (playing) requestRender();
  });
}

function makeControls(target) {
  const controls = new OrbitControls(viewer.camera, viewer.canvas);
  controls.target.fromArray(target);
  controls.update();
  controls.addEventListener('change', requestRender);
  return controls;
}

// The camera exactly as the report's PNGs of this view use it. OrbitControls takes its orbit
// axis from camera.up when it is made, so each view gets fresh controls.
function applyView(view) {
  const { camera } = viewer;
  camera.up.fromArray(view.up).normalize();
  camera.position.fromArray(view.eye);
  camera.fov = view.fov_deg;
  if (viewer.controls) viewer.controls.dispose();
  viewer.controls = makeControls(view.target);
  requestRender();
}

function resize() {
  const { renderer, camera } = viewer;
  renderer.setSize(window.innerWidth, window.innerHeight);
  camera.aspect = window.innerWidth / Math.max(1, window.innerHeight);
  requestRender();
}

function createRenderer(canvas) {
  // Sized before the context exists so that, at pixel ratio 1, its antialiased drawing buffer is
  // allocated once, at the size resize() keeps (a reallocation costs SwiftShader about 0.1 s).
  canvas.width = window.innerWidth;
  canvas.height = window.innerHeight;
  let renderer;
  try {
    renderer = new WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
  } catch (error) {
    throw new ViewerError(
      `WebGL could not start, so the 3D view cannot be shown (${error.message}). ` +
        "The report's PNG pictures show the same views.",
    );
  }
  // The report's rasterizer lights the sRGB values as they are and writes the result as is; doing
  // the same (colours, texture and output all left unconverted) makes the shading match the PNGs.
  renderer.outputColorSpace = LinearSRGBColorSpace;
  renderer.setPixelRatio(window.devicePixelRatio || 1);
  renderer.setClearColor(BACKGROUND);
  canvas.addEventListener('webglcontextlost', () =>
    reportError('the WebGL context was lost; reload the page'),
  );
  return renderer;
}

function addLights(scene, camera, up) {
  const sky = (2 * AMBIENT * SKY_GROUND_RATIO) / (1 + SKY_GROUND_RATIO);
  // three.js's Lambert divides by pi, so intensities carry a factor pi to give the terms above.
  const hemisphere = new HemisphereLight(
    new Color(1, 1, 1),
    new Color(1, 1, 1).multiplyScalar(1 / SKY_GROUND_RATIO),
    Math.PI * sky,
  );
  hemisphere.position.fromArray(up);
  scene.add(hemisphere);
  // A headlight: a child of the camera shining along its view direction.
  const headlight = new DirectionalLight(new Color(1, 1, 1), Math.PI * DIFFUSE);
  headlight.position.set(0, 0, 1);
  headlight.target = new Object3D();
  camera.add(headlight, headlight.target);
  scene.add(camera);
}

// ---- Panel ----

function rangeInput(id, min, max, step, value) {
  return element('input', {
    type: 'range',
    id,
    min: String(min),
    max: String(max),
    step: String(step),
    value: String(value),
  });
}

function layerControls(layer) {
  const { id, spec } = layer;
  const visible = element('input', {
    type: 'checkbox',
    id: `layer-${id}-visible`,
    checked: layer.object.visible,
  });
  visible.addEventListener('change', () => {
    setVisible(layer, visible.checked);
    requestRender();
  });
  const opacity = rangeInput(`layer-${id}-opacity`, 0, 1, 0.01, spec.opacity);
  opacity.title = `${layer.name}: opacity`;
  opacity.addEventListener('input', () => {
    setOpacity(layer, Number(opacity.value));
    requestRender();
  });
  layer.ui.visible = visible;
  const box = element('div', { className: 'layer' }, [
    element('div', { className: 'row' }, [
      visible,
      element('label', { htmlFor: visible.id, textContent: layer.name }),
    ]),
    element('div', { className: 'row small' }, [
      element('label', { htmlFor: opacity.id, textContent: 'opacity' }),
      opacity,
    ]),
  ]);
  layer.morphs.forEach((morph, m) => {
    const slider = rangeInput(`morph-${id}-${morph.name}`, 0, 1, 0.01, 0);
    slider.addEventListener('input', () => {
      layer.object.morphTargetInfluences[m] = Number(slider.value);
      if (!layer.object.visible) setVisible(layer, true);
      updateShape(layer);
      requestRender();
    });
    box.append(
      element('div', { className: 'row small' }, [
        element('label', { htmlFor: slider.id, textContent: morph.name }),
        slider,
      ]),
    );
  });
  if (layer.frames) {
    const count = layer.frames.positions.length;
    const play = element('button', { type: 'button', id: `seq-${id}-play`, textContent: 'Play' });
    const frame = rangeInput(`seq-${id}-frame`, 0, count - 1, 1, 0);
    const label = element('div', { id: `seq-${id}-label`, className: 'small' });
    Object.assign(layer.ui, { play, frame, label });
    play.addEventListener('click', () => {
      setPlaying(layer, !layer.playing);
      requestRender();
    });
    frame.addEventListener('input', () => {
      setFrame(layer, Number(frame.value));
      if (layer.playing) setPlaying(layer, true); // Play on from the chosen frame.
      requestRender();
    });
    box.append(element('div', { className: 'row' }, [play, frame]), label);
    setFrame(layer, layer.frame);
  }
  return box;
}

function buildPanel(panel, sceneSpec) {
  const viewButtons = sceneSpec.views.map((view) => {
    const button = element('button', {
      type: 'button',
      id: `view-${view.name}`,
      textContent: String(view.label ?? view.name),
    });
    button.addEventListener('click', () => applyView(view));
    return button;
  });
  const reset = element('button', { type: 'button', id: 'view-reset', textContent: 'Reset' });
  reset.addEventListener('click', () => applyView(sceneSpec.views[0]));

  panel.append(
    element('h2', { textContent: 'Layers' }),
    ...viewer.layers.map(layerControls),
    element('h2', { textContent: 'Views' }),
    element('div', {}, [...viewButtons, reset]),
  );
  if (sceneSpec.colorbar) {
    const { image, caption, layer } = sceneSpec.colorbar;
    const img = element('img', { src: image, alt: String(caption ?? 'colour bar') });
    img.addEventListener('error', () =>
      reportError(`the colour bar image ${image} is missing beside this page`),
    );
    const figure = element('figure', {}, [
      img,
      element('figcaption', { className: 'small', textContent: String(caption ?? '') }),
    ]);
    viewer.colorbar = { figure, layer };
    panel.append(figure);
    updateColorbar();
  }
  const notes = sceneSpec.notes || [];
  if (notes.length > 0) {
    panel.append(
      element('h2', { textContent: 'Notes' }),
      element(
        'ul',
        { className: 'small' },
        notes.map((note) => element('li', { textContent: note })),
      ),
    );
  }
  panel.append(
    element('p', {
      className: 'small',
      textContent: `Lengths in ${sceneSpec.unit || 'scene units'}. Drag: orbit; right-drag or shift-drag: pan; wheel: zoom.`,
    }),
  );
}

// ---- Start ----

async function start() {
  document.head.append(element('style', { textContent: STYLE }));
  const canvas = element('canvas', { id: 'facefit-canvas' });
  const panel = element('div', { id: 'facefit-panel' });
  errorBox = element('div', { id: 'facefit-errors', hidden: true });
  const sceneSpec = window.FACEFIT_SCENE;
  panel.append(
    element('h1', { textContent: String((sceneSpec && sceneSpec.title) || 'facefit 3D view') }),
    errorBox,
  );
  document.body.append(canvas, panel);

  checkScene(sceneSpec);
  const renderer = createRenderer(canvas);
  const scene = new Scene();
  const camera = new PerspectiveCamera(sceneSpec.views[0].fov_deg, 1, 0.1, 1000);
  addLights(scene, camera, sceneSpec.views[0].up);
  viewer = {
    renderer,
    scene,
    camera,
    canvas,
    controls: null,
    layers: [],
    colorbar: null,
    bounds: null,
  };

  const seenIds = new Set();
  const box = new Box3();
  for (const [order, spec] of sceneSpec.layers.entries()) {
    try {
      checkLayerCommon(spec, seenIds);
      const layer = await buildLayer(spec, order);
      viewer.layers.push(layer);
      scene.add(layer.object);
      box.union(layerBounds(layer));
    } catch (error) {
      if (!(error instanceof ViewerError)) throw error;
      reportError(`${error.message}; the layer is left out`);
    }
  }
  viewer.bounds = box.isEmpty()
    ? new Sphere(new Vector3(), 1)
    : box.getBoundingSphere(new Sphere());

  buildPanel(panel, sceneSpec);
  window.addEventListener('resize', resize);
  resize();
  applyView(sceneSpec.views[0]);
  renderNow();
  api.readyMs = performance.now();
  api.ready = true;
}

start().catch((error) =>
  reportError(
    error instanceof ViewerError ? error.message : `viewer failed: ${error.stack || error}`,
  ),
);
