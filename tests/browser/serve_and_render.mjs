#!/usr/bin/env node
// Real-client renderer: serves tests/browser/page.mjs, the three / three-vrm module files
// from tests/node_modules and the given asset folders on 127.0.0.1 (a random free port),
// drives Debian's headless Chromium (/usr/bin/chromium, SwiftShader WebGL) with
// puppeteer-core, and for every case (an original file and its bake) and every mode
// (`three`: plain GLTFLoader; `vrm`: GLTFLoader + @pixiv/three-vrm's VRMLoaderPlugin) records
// console errors, page errors and failed requests, the frame's draw calls and triangles, a
// PNG per view, and per-object mean sRGB colours under the original's id mask.
//
//   node serve_and_render.mjs JOB.json REPORT.json
//
// JOB.json: { "width": 512, "height": 512, "outDir": "...", "chromium": "/usr/bin/chromium",
//   "cases": [ { "name": "level", "original": "/abs/level.glb", "baked": "/abs/level_baked.glb",
//     "views": [ { "name": "default", "eye": [..], "target": [..], "fovYDegrees": 60 } ] } ] }
// The report is JSON: per case, per mode, per file (original, baked): load result, errors,
// per view calls/triangles/screenshot and object colours; real_client.mjs judges it.
// RC_DEBUG=1 prints the port and every request.
import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import puppeteer from 'puppeteer-core';

const here = path.dirname(fileURLToPath(import.meta.url));
const nodeModules = path.resolve(here, '..', 'node_modules');
const MIN_PIXELS = 50;

const [jobPath, reportPath] = process.argv.slice(2);
if (!jobPath || !reportPath) {
  console.error('usage: serve_and_render.mjs JOB.json REPORT.json');
  process.exit(2);
}
const job = JSON.parse(fs.readFileSync(jobPath, 'utf8'));
const width = job.width || 512;
const height = job.height || 512;
const outDir = path.resolve(job.outDir || path.dirname(reportPath));
fs.mkdirSync(outDir, { recursive: true });

// ---- the server: a fixed set of roots, nothing outside them ----
const roots = new Map(); // URL prefix -> real folder
roots.set('/mod/three/build/', fs.realpathSync(path.join(nodeModules, 'three/build')));
roots.set('/mod/three/examples/jsm/', fs.realpathSync(path.join(nodeModules, 'three/examples/jsm')));
roots.set('/mod/three-vrm/lib/', fs.realpathSync(path.join(nodeModules, '@pixiv/three-vrm/lib')));
const folderPrefix = new Map(); // real folder -> URL prefix
function urlFor(file) {
  const real = fs.realpathSync(file);
  const dir = path.dirname(real);
  if (!folderPrefix.has(dir)) {
    const prefix = `/a/${folderPrefix.size}/`;
    folderPrefix.set(dir, prefix);
    roots.set(prefix, dir);
  }
  return folderPrefix.get(dir) + encodeURIComponent(path.basename(real));
}
for (const c of job.cases) {
  c.originalUrl = urlFor(c.original);
  c.bakedUrl = urlFor(c.baked);
}

const importMap = {
  imports: {
    three: '/mod/three/build/three.module.js',
    'three/addons/': '/mod/three/examples/jsm/',
    '@pixiv/three-vrm': '/mod/three-vrm/lib/three-vrm.module.js',
  },
};
const pageHtml = `<!doctype html><html><head><meta charset="utf-8"><title>toonbake real client</title>
<script type="importmap">${JSON.stringify(importMap)}</script>
<style>body{margin:0;background:#222}canvas{display:block}</style></head>
<body><script type="module" src="/page.mjs"></script></body></html>`;

const mime = {
  '.js': 'text/javascript', '.mjs': 'text/javascript', '.wasm': 'application/wasm', '.json': 'application/json',
  '.gltf': 'model/gltf+json', '.glb': 'model/gltf-binary', '.vrm': 'model/gltf-binary', '.bin': 'application/octet-stream',
  '.png': 'image/png', '.jpg': 'image/jpeg', '.jpeg': 'image/jpeg', '.webp': 'image/webp', '.ktx2': 'image/ktx2',
};
const refused = [];

function resolveInRoots(urlPath) {
  for (const [prefix, root] of roots) {
    if (!urlPath.startsWith(prefix)) continue;
    const rel = urlPath.slice(prefix.length);
    if (rel.includes('\0')) return null;
    const full = path.resolve(root, rel);
    if (full !== root && !full.startsWith(root + path.sep)) return null;
    let real;
    try { real = fs.realpathSync(full); } catch { return null; }
    if (!real.startsWith(root + path.sep)) return null; // a symlink out of the root
    return real;
  }
  return null;
}

const server = http.createServer((req, res) => {
  let urlPath;
  try { urlPath = decodeURIComponent(new URL(req.url, 'http://127.0.0.1').pathname); } catch { urlPath = null; }
  if (req.method !== 'GET' && req.method !== 'HEAD') { res.writeHead(405).end(); return; }
  if (urlPath === '/' || urlPath === '/index.html') {
    res.writeHead(200, { 'content-type': 'text/html' }).end(pageHtml);
    return;
  }
  if (urlPath === '/favicon.ico') { res.writeHead(204).end(); return; }
  const file = urlPath === '/page.mjs' ? path.join(here, 'page.mjs') : urlPath && resolveInRoots(urlPath);
  if (!file || !fs.statSync(file, { throwIfNoEntry: false })?.isFile()) {
    refused.push(req.url);
    res.writeHead(404, { 'content-type': 'text/plain' }).end('not served');
    return;
  }
  res.writeHead(200, {
    'content-type': mime[path.extname(file).toLowerCase()] || 'application/octet-stream',
    'content-length': fs.statSync(file).size,
    'cache-control': 'no-store',
  });
  if (req.method === 'HEAD') { res.end(); return; }
  fs.createReadStream(file).pipe(res);
});
await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
const origin = `http://127.0.0.1:${server.address().port}`;
if (process.env.RC_DEBUG) console.log(`debug serving on ${origin}`);

// ---- the browser ----
const userDataDir = await fsp.mkdtemp(path.join(os.tmpdir(), 'toonbake-chromium-'));
const browser = await puppeteer.launch({
  executablePath: job.chromium || '/usr/bin/chromium',
  headless: true,
  userDataDir,
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
    '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update',
    '--disable-sync', `--window-size=${width},${height}`],
  protocolTimeout: 600000,
});
const browserVersion = await browser.version();

let sink = null; // where page messages go while a step runs
function record(kind, text) {
  const entry = { kind, text: String(text).slice(0, 2000) };
  if (sink) sink.push(entry); else unattributed.push(entry);
}
const unattributed = [];
const notes = [];

async function openPage() {
  const page = await browser.newPage();
  await page.setViewport({ width, height });
  page.on('console', (msg) => { if (msg.type() === 'error') record('console.error', msg.text()); });
  page.on('pageerror', (err) => record('pageerror', err && err.stack ? err.stack : err));
  if (process.env.RC_DEBUG) {
    page.on('request', (r) => console.log('debug request', r.url(), r.resourceType()));
    page.on('requestfinished', (r) => console.log('debug finished', r.url()));
  }
  // Chromium reports a fetch whose body three.js's FileLoader read to the end through its own
  // stream as ERR_ABORTED now and then (the load succeeds): with a 200 response already in,
  // that is a note, not an error. A body cut short fails the load, which reports itself.
  page.on('requestfailed', (req) => {
    const why = req.failure() ? req.failure().errorText : '';
    const resp = req.response();
    if (why === 'net::ERR_ABORTED' && resp && resp.status() === 200) notes.push(`${req.url()} ${why} after 200`);
    else record('requestfailed', `${req.url()} ${why}`);
  });
  page.on('response', (resp) => { if (resp.status() >= 400) record('http', `${resp.status()} ${resp.url()}`); });
  sink = [];
  await page.goto(`${origin}/`, { waitUntil: 'load' });
  await page.waitForFunction('window.rc && window.rc.ready', { timeout: 60000 });
  const setupErrors = sink;
  sink = null;
  return { page, setupErrors };
}

function savePng(dataUrl, file) {
  fs.writeFileSync(file, Buffer.from(dataUrl.replace(/^data:image\/png;base64,/, ''), 'base64'));
}

function means(sums, names) {
  const out = {};
  for (const [id, [r, g, b, n]] of Object.entries(sums)) {
    if (n < MIN_PIXELS) continue;
    out[names[id]] = { pixels: n, srgb: [r / n, g / n, b / n] };
  }
  return out;
}

const report = {
  chromium: browserVersion,
  width, height, minPixels: MIN_PIXELS,
  lights: 'hemisphere (sky #ffffff, ground #444444, 1.0) + directional #ffffff 2.0 from (1, 2, 1.5); file lights off',
  cases: [],
};
const t0 = Date.now();
for (const c of job.cases) {
  const tc = Date.now();
  const { page, setupErrors } = await openPage();
  const caseOut = { name: c.name, original: c.original, baked: c.baked, views: c.views, setupErrors, modes: {} };
  let names = [];
  for (const mode of ['three', 'vrm']) {
    const modeOut = {};
    for (const which of ['original', 'baked']) {
      sink = [];
      const url = which === 'original' ? c.originalUrl : c.bakedUrl;
      const entry = { load: null, frames: {} };
      try {
        entry.load = await page.evaluate((u, m, w, h) => window.rc.load(u, m, w, h), url, mode, width, height);
        if (entry.load.ok) {
          if (mode === 'three' && which === 'original') {
            entry.mask = await page.evaluate((v, w, h) => window.rc.buildMask(v, w, h), c.views, width, height);
            names = await page.evaluate(() => window.rc.maskNames());
          }
          for (const view of c.views) {
            const f = await page.evaluate((v, w, h) => window.rc.render(v, w, h), view, width, height);
            const png = path.join(outDir, `${c.name}.${which}.${mode}.${view.name}.png`);
            savePng(f.png, png);
            entry.frames[view.name] = { calls: f.calls, triangles: f.triangles, screenshot: png, objects: means(f.sums, names) };
          }
        }
        await page.evaluate(() => window.rc.unload());
      } catch (e) {
        record('driver', e && e.message ? e.message : e);
      }
      entry.errors = sink;
      sink = null;
      modeOut[which] = entry;
      const fr = Object.values(entry.frames)[0];
      console.log(`${c.name} ${mode} ${which}: ${entry.load && entry.load.ok ? 'loaded' : 'NOT loaded'}` +
        (fr ? `, ${fr.calls} draws, ${fr.triangles} triangles` : '') + `, ${entry.errors.length} errors`);
    }
    caseOut.modes[mode] = modeOut;
  }
  caseOut.objectNames = names.length;
  caseOut.seconds = (Date.now() - tc) / 1000;
  await page.close();
  report.cases.push(caseOut);
}
report.unattributed = unattributed;
report.notes = notes;
report.refusedRequests = refused;
report.seconds = (Date.now() - t0) / 1000;
await browser.close();
server.close();
await fsp.rm(userDataDir, { recursive: true, force: true });
fs.writeFileSync(reportPath, JSON.stringify(report, null, 1));
console.log(`serve_and_render: ${job.cases.length} cases in ${report.seconds.toFixed(1)} s, report ${reportPath}`);
