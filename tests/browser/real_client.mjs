#!/usr/bin/env node
// The real-client test's steps (tests/browser/real_client_test.sh runs them; docs/testing.md).
//   node real_client.mjs prepare TOONBAKE ASSETS OUT   bake each case of real_client_cases.json
//                                                      with the default bake, take the cameras
//                                                      from `toonbake render --stats`, write OUT/job.json
//   node real_client.mjs check KIND OUT                KIND: errors | draws | colours | fixture-colours
//                                                      reads OUT/report.json, prints the figures, exits 1 on a failure
import fs from 'node:fs';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const table = JSON.parse(fs.readFileSync(path.join(here, 'real_client_cases.json'), 'utf8'));

function gltfJson(file) {
  const b = fs.readFileSync(file);
  if (b.readUInt32LE(0) === 0x46546c67) return JSON.parse(b.subarray(20, 20 + b.readUInt32LE(12)).toString('utf8'));
  return JSON.parse(b.toString('utf8'));
}

function run(cmd, args) {
  console.log(`+ ${[cmd, ...args].join(' ')}`);
  return execFileSync(cmd, args, { stdio: ['ignore', 'pipe', 'pipe'], encoding: 'utf8' });
}

// Views from `toonbake render --stats` of FILE: `default` (no --camera), `path:N`
// (--camera-path N) and { name, camera: "ex,ey,ez,tx,ty,tz" } (--camera).
function cameras(cli, file, views, work, name) {
  const out = [];
  for (const v of views) {
    const png = path.join(work, `${name}.camera.png`);
    const stats = path.join(work, `${name}.camera.json`);
    const args = ['render', file, '-o', png, '--stats', stats, '--width', String(table.width), '--height', String(table.height)];
    const m = typeof v === 'string' ? /^path:(\d+)$/.exec(v) : null;
    if (m) args.push('--camera-path', m[1]);
    else if (typeof v === 'object' && v.camera) args.push(`--camera=${v.camera}`);
    else if (v !== 'default') throw new Error(`unknown view ${JSON.stringify(v)}`);
    run(cli, args);
    const s = JSON.parse(fs.readFileSync(stats, 'utf8'));
    const frames = s.frames ? s.frames.map((f) => f.camera) : [s.camera];
    frames.forEach((c, i) => out.push({ name: m ? `path${i}` : typeof v === 'object' ? v.name : 'default', eye: c.eye, target: c.target, fovYDegrees: c.fovYDegrees }));
    for (const f of fs.readdirSync(work)) if (f.startsWith(`${name}.camera`)) fs.rmSync(path.join(work, f));
  }
  return out;
}

function prepare(cli, assets, work) {
  fs.mkdirSync(work, { recursive: true });
  const shots = path.join(work, 'screenshots');
  fs.rmSync(shots, { recursive: true, force: true });
  const job = { width: table.width, height: table.height, outDir: shots, cases: [], skipped: [] };
  for (const c of table.cases) {
    let original;
    const fx = /^fixture:(.+)$/.exec(c.input);
    if (fx) {
      original = path.join(work, `${c.name}.glb`);
      run(cli, ['fixture', fx[1], '-o', original]);
    } else {
      original = path.join(assets, c.input);
      if (!fs.existsSync(original)) {
        console.log(`real_client: ${c.name}: ${original} absent (../shared/assets): skipped`);
        job.skipped.push(c.name);
        continue;
      }
    }
    const baked = path.join(work, `${c.name}.baked.glb`);
    run(cli, ['bake', original, '-o', baked, '-q', ...(c.bakeArgs || [])]);
    // The camera is the one our runtime frames the original with; where `toonbake render`
    // refuses the original (external images, Draco), the bake's: same geometry, same bounds.
    let views;
    let cameraFrom = 'original';
    try {
      views = cameras(cli, original, c.views, work, c.name);
    } catch (e) {
      console.log(`real_client: ${c.name}: toonbake render refused the original (${String(e.stderr || e.message).trim()}); camera from the bake`);
      views = cameras(cli, baked, c.views, work, c.name);
      cameraFrom = 'baked';
    }
    job.cases.push({ name: c.name, original, baked, views, cameraFrom });
  }
  fs.writeFileSync(path.join(work, 'job.json'), JSON.stringify(job, null, 1));
  console.log(`real_client: ${job.cases.length} cases prepared, ${job.skipped.length} skipped`);
}

// ---- colour measures ----
// Each object's mean sRGB colour goes to OKLab; its chroma per unit lightness, (a, b) / L,
// does not change when linear RGB is scaled (OKLab is a linear map of the cube root of LMS), so
// a brighter or darker shading of the same colour (toon bands against PBR, N.L, light
// intensity) gives the same value. `shift` is how far the bake's (a, b) / L moved from the
// original's, relative to the original's own chroma (floored for near-greys): a colour that
// turns white or grey shifts by about 1, a colour that keeps its hue and half its saturation
// by at most 0.5. `lum` is log2 of the luminance ratio, judged only where both files are
// shaded alike (three mode).
const lin = (c) => { const x = c / 255; return x <= 0.04045 ? x / 12.92 : ((x + 0.055) / 1.055) ** 2.4; };
function oklab(srgb) {
  const [r, g, b] = srgb.map(lin);
  const l = Math.cbrt(0.4122214708 * r + 0.5363325363 * g + 0.0514459929 * b);
  const m = Math.cbrt(0.2119034982 * r + 0.6806995451 * g + 0.1073969566 * b);
  const s = Math.cbrt(0.0883024619 * r + 0.2817188376 * g + 0.6299787005 * b);
  return [0.2104542553 * l + 0.793617785 * m - 0.0040720468 * s, 1.9779984951 * l - 2.428592205 * m + 0.4505937099 * s,
    0.0259040371 * l + 0.7827717662 * m - 0.808675766 * s];
}
function colourDiff(o, b, tol) {
  const A = oklab(o);
  const B = oklab(b);
  const ca = [A[1] / Math.max(A[0], 1e-4), A[2] / Math.max(A[0], 1e-4)];
  const cb = [B[1] / Math.max(B[0], 1e-4), B[2] / Math.max(B[0], 1e-4)];
  const chromaO = Math.hypot(...ca);
  const shift = Math.hypot(ca[0] - cb[0], ca[1] - cb[1]) / Math.max(chromaO, tol.chromaFloor);
  const Y = (c) => { const l = c.map(lin); return 0.2126 * l[0] + 0.7152 * l[1] + 0.0722 * l[2]; };
  const lum = Math.log2((Y(b) + 0.01) / (Y(o) + 0.01));
  return { lightness: A[0], chroma: chromaO, chromaBaked: Math.hypot(...cb), shift, lum, srgb: Math.hypot(o[0] - b[0], o[1] - b[1], o[2] - b[2]) };
}

// Which measures judge an object: chroma where the original is light enough to have a
// measurable colour (and, under three-vrm, not clipped: MToon is brighter than PBR and a
// reference at 255 has lost its chroma already); luminance only in three mode.
function judged(row, tol) {
  const chroma = row.lightness >= tol.minLightness && (row.mode === 'three' || Math.max(...row.original) < tol.clipped);
  const lum = row.mode === 'three';
  return { chroma, lum };
}
function passes(row, tol) {
  const j = judged(row, tol);
  return (!j.chroma || row.shift <= tol.relativeChroma) && (!j.lum || Math.abs(row.lum) <= tol.threeLog2Luminance);
}

function objectRows(report) {
  const rows = [];
  for (const c of report.cases) {
    for (const [mode, m] of Object.entries(c.modes)) {
      const o = m.original;
      const b = m.baked;
      if (!o || !b) continue;
      for (const [view, fo] of Object.entries(o.frames || {})) {
        const fb = (b.frames || {})[view];
        for (const [obj, mo] of Object.entries(fo.objects)) {
          const mb = fb && fb.objects[obj];
          rows.push({ case: c.name, mode, view, object: obj, pixels: mo.pixels, original: mo.srgb, baked: mb ? mb.srgb : null, ...(mb ? colourDiff(mo.srgb, mb.srgb, table.tolerance) : {}) });
        }
      }
    }
  }
  return rows;
}

const fmtC = (c) => (c ? `(${c.map((x) => Math.round(x)).join(',')})` : '-');

function check(kind, work) {
  const reportPath = path.join(work, 'report.json');
  if (!fs.existsSync(reportPath)) { console.log(`real_client: ${reportPath} absent: run RealClient.Run first`); return 1; }
  const report = JSON.parse(fs.readFileSync(reportPath, 'utf8'));
  const job = JSON.parse(fs.readFileSync(path.join(work, 'job.json'), 'utf8'));
  const byName = Object.fromEntries(table.cases.map((c) => [c.name, c]));
  const tol = table.tolerance;
  let failures = 0;
  let checks = 0;
  const fail = (msg) => { failures++; console.log(`FAIL ${msg}`); };
  console.log(`real_client: ${report.chromium}, ${report.width}x${report.height}, lights: ${report.lights}`);
  if (job.skipped.length) console.log(`real_client: skipped (assets absent): ${job.skipped.join(', ')}`);

  if (kind === 'errors') {
    for (const c of report.cases) {
      const t = byName[c.name];
      const bakedJson = gltfJson(c.baked);
      const originalJson = gltfJson(c.original);
      for (const ext of t.originalExtensions || []) { checks++; if (!(originalJson.extensionsUsed || []).includes(ext)) fail(`${c.name}: the original does not use ${ext}`); }
      for (const ext of t.bakedExtensions || []) { checks++; if (!(bakedJson.extensionsUsed || []).includes(ext)) fail(`${c.name}: the bake does not use ${ext}`); }
      for (const e of c.setupErrors) fail(`${c.name}: page set-up: ${e.kind}: ${e.text.split('\n')[0]}`);
      for (const [mode, m] of Object.entries(c.modes)) {
        for (const which of ['original', 'baked']) {
          const r = m[which];
          checks++;
          const loaded = r.load && r.load.ok;
          console.log(`${c.name} ${mode} ${which}: ${loaded ? `loaded (${r.load.materials.join(', ')}${r.load.isVrm ? `, VRM ${r.load.vrmMeta}` : ''})` : 'NOT loaded'}, ${r.errors.length} errors`);
          if (!loaded) fail(`${c.name} ${mode} ${which}: not loaded: ${r.load ? r.load.error : 'no result'}`);
          for (const e of r.errors) fail(`${c.name} ${mode} ${which}: ${e.kind}: ${e.text.split('\n')[0]}`);
          if (mode === 'vrm' && loaded) { checks++; if (r.load.isVrm !== t.vrm) fail(`${c.name} vrm ${which}: three-vrm ${r.load.isVrm ? 'found' : 'found no'} VRM, expected ${t.vrm ? 'one' : 'none'}`); }
        }
      }
    }
    for (const e of report.unattributed || []) fail(`outside any load: ${e.kind}: ${e.text.split('\n')[0]}`);
    for (const u of report.refusedRequests || []) fail(`request refused by the server: ${u}`);
  } else if (kind === 'draws') {
    for (const c of report.cases) {
      const t = byName[c.name];
      const bt = c.modes.three.baked;
      const bv = c.modes.vrm.baked;
      for (const view of c.views.map((v) => v.name)) {
        const f3 = bt.frames[view];
        const fv = bv.frames[view];
        const o3 = c.modes.three.original.frames[view];
        const ov = c.modes.vrm.original.frames[view];
        console.log(`${c.name} ${view}: draws/triangles original three ${o3 ? `${o3.calls}/${o3.triangles}` : '-'}, vrm ${ov ? `${ov.calls}/${ov.triangles}` : '-'}; baked three ${f3 ? `${f3.calls}/${f3.triangles}` : '-'}, vrm ${fv ? `${fv.calls}/${fv.triangles}` : '-'}`);
        checks++;
        if (!f3 || !fv) { fail(`${c.name} ${view}: the bake drew no frame in ${!f3 ? 'three' : 'vrm'} mode (RealClient.Errors says why)`); continue; }
        if (f3.calls === 0) fail(`${c.name} ${view}: the bake makes no draw call in three mode`);
        // A bake that keeps the scene (--target gpu-driven) must load as the original does.
        if (t.sameDrawsAsOriginal) {
          checks++;
          if (!o3 || !ov || f3.calls !== o3.calls || fv.calls !== ov.calls || f3.triangles !== o3.triangles)
            fail(`${c.name} ${view}: the bake draws ${f3.calls}/${fv.calls} (three/vrm) with ${f3.triangles} triangles, the original ${o3 ? o3.calls : '-'}/${ov ? ov.calls : '-'} with ${o3 ? o3.triangles : '-'}`);
        }
        if (fv.calls > f3.calls && !t.hullOutline) fail(`${c.name} ${view}: three-vrm draws the bake ${fv.calls} times, plain three.js ${f3.calls}, and no source material asks for a hull outline`);
      }
    }
  } else if (kind === 'colours' || kind === 'fixture-colours') {
    const want = kind === 'colours' ? 'Colours' : 'FixtureColours';
    const names = new Set(table.cases.filter((c) => c.colourCheck === want).map((c) => c.name));
    const covered = report.cases.filter((c) => names.has(c.name));
    console.log(`tolerance: chroma shift <= ${tol.relativeChroma} (OKLab (a, b) / L, relative to the original's chroma, floor ${tol.chromaFloor}) where the original's L >= ${tol.minLightness} (under three-vrm also below ${tol.clipped} in every channel); |log2 luminance ratio| <= ${tol.threeLog2Luminance} in three mode; objects with >= ${report.minPixels} eroded mask pixels`);
    const unloaded = new Set();
    for (const c of covered) {
      for (const mode of ['three', 'vrm']) {
        const m = c.modes[mode];
        if (!m.baked.load || !m.baked.load.ok || !m.original.load || !m.original.load.ok) {
          checks++;
          unloaded.add(`${c.name} ${mode}`);
          fail(`${c.name} ${mode}: ${!m.original.load || !m.original.load.ok ? 'original' : 'bake'} not loaded: no colours to compare (RealClient.Errors says why)`);
        }
      }
    }
    const rows = objectRows(report).filter((r) => names.has(r.case) && !unloaded.has(`${r.case} ${r.mode}`));
    const short = (o) => o.split('/').slice(-2).map((p) => p.replace(/#\d+$/, '')).join('/');
    for (const c of covered) {
      for (const mode of ['three', 'vrm']) {
        const rs = rows.filter((r) => r.case === c.name && r.mode === mode);
        if (!rs.length) continue;
        const measured = rs.filter((r) => r.baked);
        const chromaRows = measured.filter((r) => judged(r, tol).chroma);
        const bad = measured.filter((r) => !passes(r, tol));
        const worst = chromaRows.reduce((a, r) => (!a || r.shift > a.shift ? r : a), null);
        const worstL = measured.reduce((a, r) => (!a || Math.abs(r.lum) > Math.abs(a.lum) ? r : a), null);
        console.log(`${c.name} ${mode}: ${measured.length} objects, chroma judged on ${chromaRows.length}, ${bad.length} beyond tolerance; ` +
          `worst chroma shift ${worst ? `${worst.shift.toFixed(2)} (${worst.view} ${short(worst.object)} ${fmtC(worst.original)} -> ${fmtC(worst.baked)})` : '-'}; ` +
          `worst |log2 lum| ${worstL ? `${Math.abs(worstL.lum).toFixed(2)} (${worstL.view} ${short(worstL.object)} ${fmtC(worstL.original)} -> ${fmtC(worstL.baked)})` : '-'}`);
        for (const r of rs) {
          checks++;
          if (!r.baked) { fail(`${c.name} ${mode} ${r.view} ${r.object}: no baked frame`); continue; }
          if (!passes(r, tol)) {
            fail(`${c.name} ${mode} ${r.view} ${short(r.object)} (${r.pixels} px): original ${fmtC(r.original)} baked ${fmtC(r.baked)}: chroma shift ${r.shift.toFixed(2)} (chroma ${r.chroma.toFixed(3)} -> ${r.chromaBaked.toFixed(3)}), log2 luminance ${r.lum.toFixed(2)}`);
          }
        }
      }
    }
    fs.writeFileSync(path.join(work, `${kind}.objects.json`), JSON.stringify(rows, null, 1));
  } else {
    console.log(`unknown check ${kind}`);
    return 2;
  }
  console.log(`real_client ${kind}: ${checks - failures} passed, ${failures} failed`);
  return failures ? 1 : 0;
}

const [cmd, ...args] = process.argv.slice(2);
if (cmd === 'prepare' && args.length === 3) prepare(...args);
else if (cmd === 'check' && args.length === 2) process.exit(check(...args));
else {
  console.error('usage: real_client.mjs prepare TOONBAKE ASSETS OUT | check errors|draws|colours|fixture-colours OUT');
  process.exit(2);
}
