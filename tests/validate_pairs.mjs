#!/usr/bin/env node
// For every "input<TAB>output" line of the manifests given, runs the Khronos
// validator (through validate.mjs) on both; fails if an input with no errors
// gave an output with errors. Prints a one-line summary.
//   node tests/validate_pairs.mjs MANIFEST.tsv...
import { execFileSync } from 'node:child_process';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const manifests = process.argv.slice(2);
if (!manifests.length) {
  process.stderr.write('usage: node tests/validate_pairs.mjs MANIFEST.tsv...\n');
  process.exit(2);
}

function validate(files) {
  const result = new Map();
  for (let i = 0; i < files.length; i += 200) {
    const chunk = files.slice(i, i + 200);
    let out;
    try {
      out = execFileSync('node', [path.join(here, 'validate.mjs'), '--', ...chunk], { maxBuffer: 1 << 28 }).toString();
    } catch (e) {
      if (e.status !== 1) throw e;
      out = e.stdout.toString();
    }
    for (const line of out.split('\n')) if (line.trim()) {
      const r = JSON.parse(line);
      result.set(r.file, r);
    }
  }
  return result;
}

// Inputs the validator passes only because it cannot see their images, with the reason.
const KNOWN = new Map([
  ['bevy/assets/models/AnisotropyBarnLamp/AnisotropyBarnLamp.gltf',
   'textures name external .ktx2 images directly (no KHR_texture_basisu, no mimeType): the validator cannot tell ' +
   'their type in the input, but sees image/ktx2 once toonbake embeds them with their sniffed mimeType'],
]);

let pairs = [];
for (const m of manifests) {
  if (!fs.existsSync(m)) {
    process.stderr.write(`validate_pairs: ${m} does not exist (did the round-trip test run?)\n`);
    process.exit(1);
  }
  for (const line of fs.readFileSync(m, 'utf8').split('\n')) if (line) pairs.push(line.split('\t'));
}
const inputs = validate(pairs.map((p) => p[0]));
const outputs = validate(pairs.map((p) => p[1]));
let clean = 0, failures = 0;
for (const [input, output] of pairs) {
  if (inputs.get(input).numErrors !== 0) continue;
  const known = [...KNOWN.keys()].find((k) => input.endsWith(k));
  if (known) {
    console.log(`known: ${input}: ${KNOWN.get(known)}`);
    continue;
  }
  ++clean;
  const r = outputs.get(output);
  if (r.numErrors !== 0) {
    ++failures;
    console.log(`FAIL ${output} (from ${input}): ${r.numErrors} errors: ${JSON.stringify(r.errors.slice(0, 3))}`);
  }
}
console.log(`validated ${pairs.length} outputs; ${clean} came from validator-clean inputs; ${failures} of those have errors`);
process.exit(failures || clean === 0 ? 1 : 0);
