#!/usr/bin/env node
// Diagnostic only (not used by the ctest entries): copies a GLB with every strided buffer
// view lengthened to what three.js r187's GLTFLoader reads. Its interleaved path makes
// `new TypedArray(view, floor(byteOffset / stride) * stride, count * stride / elementBytes)`,
// which needs count * stride bytes, while glTF only asks for
// byteOffset + (count - 1) * stride + elementSize: a valid file whose last element is not
// padded to the stride throws `RangeError: Invalid typed array length` in three.js.
// real_client_test.sh runs on padded copies when TOONBAKE_RC_PAD_VIEWS=1, to measure the rest
// of a bake while that defect is open.
//   node pad_strided_views.mjs IN.glb OUT.glb
import fs from 'node:fs';

const [input, output] = process.argv.slice(2);
const b = fs.readFileSync(input);
if (b.readUInt32LE(0) !== 0x46546c67) throw new Error(`${input}: not a GLB`);
const jsonLen = b.readUInt32LE(12);
const json = JSON.parse(b.subarray(20, 20 + jsonLen).toString('utf8'));
let bin = null;
if (20 + jsonLen < b.length) {
  const binLen = b.readUInt32LE(20 + jsonLen);
  bin = b.subarray(28 + jsonLen, 28 + jsonLen + binLen);
}
const views = json.bufferViews || [];
if ((json.buffers || []).length > 1 || views.some((v) => v.buffer !== 0 || (v.extensions && v.extensions.EXT_meshopt_compression))) {
  throw new Error(`${input}: more than one buffer or meshopt views: not handled`);
}
const need = views.map((v) => v.byteLength);
let padded = 0;
for (const a of json.accessors || []) {
  if (a.bufferView === undefined) continue;
  const v = views[a.bufferView];
  if (!v.byteStride) continue;
  const off = a.byteOffset || 0;
  const n = Math.floor(off / v.byteStride) * v.byteStride + a.count * v.byteStride;
  if (n > need[a.bufferView]) need[a.bufferView] = n;
}
const parts = [];
let cursor = 0;
views.forEach((v, i) => {
  const start = (cursor + 15) & ~15;
  if (start > cursor) parts.push(Buffer.alloc(start - cursor));
  const src = bin.subarray(v.byteOffset || 0, (v.byteOffset || 0) + v.byteLength);
  parts.push(src);
  if (need[i] > v.byteLength) { parts.push(Buffer.alloc(need[i] - v.byteLength)); padded++; }
  v.byteOffset = start;
  v.byteLength = need[i];
  cursor = start + need[i];
});
const tail = (4 - (cursor % 4)) % 4;
if (tail) parts.push(Buffer.alloc(tail));
const newBin = Buffer.concat(parts);
if (json.buffers && json.buffers[0]) json.buffers[0].byteLength = newBin.length;
let js = Buffer.from(JSON.stringify(json), 'utf8');
js = Buffer.concat([js, Buffer.alloc((4 - (js.length % 4)) % 4, 0x20)]);
const header = Buffer.alloc(12);
header.writeUInt32LE(0x46546c67, 0);
header.writeUInt32LE(2, 4);
header.writeUInt32LE(12 + 8 + js.length + (bin ? 8 + newBin.length : 0), 8);
const jsonHead = Buffer.alloc(8);
jsonHead.writeUInt32LE(js.length, 0);
jsonHead.writeUInt32LE(0x4e4f534a, 4);
const out = [header, jsonHead, js];
if (bin) {
  const binHead = Buffer.alloc(8);
  binHead.writeUInt32LE(newBin.length, 0);
  binHead.writeUInt32LE(0x004e4942, 4);
  out.push(binHead, newBin);
}
fs.writeFileSync(output, Buffer.concat(out));
console.log(`pad_strided_views: ${input}: ${padded} of ${views.length} views lengthened`);
