// In-page half of the real-client test (tests/browser/serve_and_render.mjs serves it).
// three.js r187 GLTFLoader, with or without @pixiv/three-vrm's VRMLoaderPlugin, renders one
// frame of a glTF/GLB/VRM from a given camera under fixed lights, and measures it under the
// per-object id mask of the original file. Everything is driven from Node through window.rc.
import * as THREE from 'three';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';
import { DRACOLoader } from 'three/addons/loaders/DRACOLoader.js';
import { MeshoptDecoder } from 'three/addons/libs/meshopt_decoder.module.js';
import { VRMLoaderPlugin } from '@pixiv/three-vrm';

// The fixed lights every frame is rendered with (docs/testing.md repeats them): a hemisphere
// light (sky white, ground 0x444444, intensity 1) and one white directional light of intensity
// 2 shining from +X +Y +Z (direction (1, 2, 1.5) normalized, towards the view's target).
// Lights the file itself carries (KHR_lights_punctual) are switched off, so that every file
// and every bake is seen under the same two lights (the fixture's own sun, intensity 3, on top
// of them clipped its roofs to white).
const HEMI = { sky: 0xffffff, ground: 0x444444, intensity: 1.0 };
const SUN = { color: 0xffffff, intensity: 2.0, direction: [1, 2, 1.5] };
const BACKGROUND = 0x6f7f8f;

let state = null; // { renderer, scene, gltf, vrm, mode }
let masks = null; // { names: [...], views: { viewName: Int32Array (-1 background) } }

function makeRenderer(width, height) {
  const canvas = document.createElement('canvas');
  canvas.width = width;
  canvas.height = height;
  document.body.appendChild(canvas);
  const renderer = new THREE.WebGLRenderer({ canvas, antialias: false, preserveDrawingBuffer: true });
  renderer.setPixelRatio(1);
  renderer.setSize(width, height, false);
  renderer.setClearColor(BACKGROUND, 1);
  return renderer;
}

function makeLoader(mode) {
  const loader = new GLTFLoader();
  const draco = new DRACOLoader();
  draco.setDecoderPath('/mod/three/examples/jsm/libs/draco/');
  loader.setDRACOLoader(draco);
  loader.setMeshoptDecoder(MeshoptDecoder);
  if (mode === 'vrm') loader.register((parser) => new VRMLoaderPlugin(parser));
  return { loader, draco };
}

function camera(view, aspect) {
  const eye = new THREE.Vector3(...view.eye);
  const target = new THREE.Vector3(...view.target);
  const d = Math.max(eye.distanceTo(target), 1e-3);
  const cam = new THREE.PerspectiveCamera(view.fovYDegrees, aspect, d / 500, d * 50);
  cam.position.copy(eye);
  cam.up.set(0, 1, 0);
  cam.lookAt(target);
  cam.updateMatrixWorld(true);
  return cam;
}

function addFixedLights(scene, view) {
  const group = new THREE.Group();
  group.name = '__rc_lights';
  group.add(new THREE.HemisphereLight(HEMI.sky, HEMI.ground, HEMI.intensity));
  const sun = new THREE.DirectionalLight(SUN.color, SUN.intensity);
  const target = new THREE.Vector3(...view.target);
  const dir = new THREE.Vector3(...SUN.direction).normalize();
  sun.position.copy(target).addScaledVector(dir, 10);
  sun.target.position.copy(target);
  group.add(sun);
  group.add(sun.target);
  scene.add(group);
  return group;
}

// Node path of an object: names from the scene root down, each with its index among its
// parent's children so that unnamed or equally named siblings stay apart.
function nodePath(obj, root) {
  const parts = [];
  for (let o = obj; o && o !== root; o = o.parent) {
    const i = o.parent ? o.parent.children.indexOf(o) : 0;
    parts.push(`${o.name || o.type}#${i}`);
  }
  return parts.reverse().join('/');
}

function meshesOf(root) {
  const out = [];
  root.traverse((o) => { if (o.isMesh) out.push(o); });
  return out;
}

async function load(url, mode, width, height) {
  if (state) unload();
  const renderer = makeRenderer(width, height);
  const { loader, draco } = makeLoader(mode);
  const t0 = performance.now();
  let gltf;
  try {
    gltf = await loader.loadAsync(url);
  } catch (e) {
    draco.dispose();
    state = { renderer, scene: null, mode };
    console.error(`load failed: ${e && e.stack ? e.stack : e}`);
    return { ok: false, error: String(e && e.message ? e.message : e) };
  }
  draco.dispose();
  const vrm = mode === 'vrm' ? gltf.userData.vrm || null : null;
  const scene = new THREE.Scene();
  scene.add(vrm ? vrm.scene : gltf.scene);
  scene.updateMatrixWorld(true);
  state = { renderer, scene, gltf, vrm, mode };
  const meshes = meshesOf(scene);
  let fileLights = 0;
  scene.traverse((o) => { if (o.isLight) { fileLights++; o.visible = false; } });
  return {
    ok: true,
    isVrm: !!vrm,
    vrmMeta: vrm ? (vrm.meta && (vrm.meta.metaVersion || 'unknown')) : null,
    meshes: meshes.length,
    fileLights,
    materials: [...new Set(meshes.flatMap((m) => (Array.isArray(m.material) ? m.material : [m.material]).map((x) => (x.isMToonMaterial ? 'MToonMaterial' : x.type))))],
    loadMs: Math.round(performance.now() - t0),
  };
}

function unload() {
  if (!state) return;
  const { renderer, scene } = state;
  if (scene) {
    scene.traverse((o) => {
      if (o.geometry) o.geometry.dispose();
      if (o.material) for (const m of Array.isArray(o.material) ? o.material : [o.material]) {
        for (const v of Object.values(m)) if (v && v.isTexture) v.dispose();
        m.dispose();
      }
    });
  }
  renderer.dispose();
  renderer.forceContextLoss();
  renderer.domElement.remove();
  state = null;
}

// Id mask of the current scene (meant for the original in plain three.js): every Mesh in a
// flat unique colour (index + 1 in 24 bits), rendered to an 8-bit target without tone
// mapping, colour management or antialiasing; then eroded by one pixel (a pixel belongs to
// an object only if its 3x3 neighbourhood all does).
function buildMask(views, width, height) {
  const { renderer, scene } = state;
  const meshes = meshesOf(scene);
  const names = meshes.map((m) => nodePath(m, scene));
  const saved = meshes.map((m) => m.material);
  const hidden = [];
  scene.traverse((o) => { if ((o.isPoints || o.isLine || o.isSprite) && o.visible) { o.visible = false; hidden.push(o); } });
  meshes.forEach((m, i) => {
    const id = i + 1;
    const src = Array.isArray(m.material) ? m.material[0] : m.material;
    const mat = new THREE.MeshBasicMaterial({ side: src ? src.side : THREE.FrontSide, toneMapped: false, fog: false });
    mat.color.setRGB(((id >> 16) & 255) / 255, ((id >> 8) & 255) / 255, (id & 255) / 255, THREE.LinearSRGBColorSpace);
    m.material = mat;
  });
  const target = new THREE.WebGLRenderTarget(width, height, { samples: 0, depthBuffer: true });
  const prevBg = scene.background;
  scene.background = null;
  renderer.setClearColor(0x000000, 1);
  const buf = new Uint8Array(width * height * 4);
  const out = { names, views: {} };
  const pixels = {};
  for (const view of views) {
    renderer.setRenderTarget(target);
    renderer.clear();
    renderer.render(scene, camera(view, width / height));
    renderer.readRenderTargetPixels(target, 0, 0, width, height, buf);
    renderer.setRenderTarget(null);
    const raw = new Int32Array(width * height);
    for (let p = 0; p < width * height; p++) {
      const id = (buf[4 * p] << 16) | (buf[4 * p + 1] << 8) | buf[4 * p + 2];
      raw[p] = id >= 1 && id <= meshes.length ? id - 1 : -1;
    }
    const eroded = new Int32Array(width * height).fill(-1);
    const counts = {};
    for (let y = 1; y < height - 1; y++) {
      for (let x = 1; x < width - 1; x++) {
        const p = y * width + x;
        const id = raw[p];
        if (id < 0) continue;
        let same = true;
        for (let dy = -1; dy <= 1 && same; dy++) for (let dx = -1; dx <= 1; dx++) if (raw[p + dy * width + dx] !== id) { same = false; break; }
        if (same) { eroded[p] = id; counts[id] = (counts[id] || 0) + 1; }
      }
    }
    out.views[view.name] = eroded;
    pixels[view.name] = counts;
  }
  target.dispose();
  meshes.forEach((m, i) => { m.material.dispose(); m.material = saved[i]; });
  for (const o of hidden) o.visible = true;
  scene.background = prevBg;
  renderer.setClearColor(BACKGROUND, 1);
  masks = out;
  return { objects: names.length, pixels };
}

// One frame of the current scene from a view: draw calls and triangles of that frame, the
// PNG, and per mask object the sum of the frame's sRGB bytes over the pixels it owns.
function render(view, width, height) {
  const { renderer, scene } = state;
  const lights = addFixedLights(scene, view);
  renderer.setRenderTarget(null);
  renderer.info.reset();
  renderer.render(scene, camera(view, width / height));
  const info = { calls: renderer.info.render.calls, triangles: renderer.info.render.triangles };
  const gl = renderer.getContext();
  const buf = new Uint8Array(width * height * 4);
  gl.readPixels(0, 0, width, height, gl.RGBA, gl.UNSIGNED_BYTE, buf);
  const png = renderer.domElement.toDataURL('image/png');
  scene.remove(lights);
  const objects = {};
  const mask = masks && masks.views[view.name];
  if (mask) {
    for (let p = 0; p < width * height; p++) {
      const id = mask[p];
      if (id < 0) continue;
      const o = objects[id] || (objects[id] = [0, 0, 0, 0]);
      o[0] += buf[4 * p]; o[1] += buf[4 * p + 1]; o[2] += buf[4 * p + 2]; o[3]++;
    }
  }
  return { ...info, png, sums: objects };
}

window.rc = {
  ready: true,
  revision: THREE.REVISION,
  load,
  unload,
  buildMask: (views, w, h) => buildMask(views, w, h),
  maskNames: () => (masks ? masks.names : []),
  clearMask: () => { masks = null; },
  render,
};
