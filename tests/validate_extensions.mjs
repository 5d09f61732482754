#!/usr/bin/env node
// Validate every TOONBAKE_* glTF extension object in baked files against its JSON Schema in
// docs/extensions/ (ajv, pinned in tests/package-lock.json; run `npm ci` in tests/ first).
//
//   node tests/validate_extensions.mjs [--schemas DIR] [--expect-all] FILE...
//
// FILE: .gltf (JSON) or .glb/.vrm (the GLB JSON chunk). Every "extensions" object anywhere in
// the document (root, nodes, meshes, primitives, materials, texture infos, ...; not inside
// "extras") is searched for TOONBAKE_* members, and each one is validated with the schema whose
// "title" (else file name without .schema.json) is its name. A TOONBAKE_* name in
// extensionsUsed/extensionsRequired also needs a schema.
//
// Prints one line per problem, `FILE: /json/pointer: message` (an extension with no schema,
// a schema violation; `FILE: message` for a file that cannot be read), then one summary line with the count of
// validated objects per extension. --expect-all also makes it a problem when a schema in DIR
// validated no object in any FILE (so the test cannot pass by finding nothing).
//
// Exit code: 0 if there were no problems, 1 otherwise, 2 on usage error or a bad schema.

import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import Ajv2020 from 'ajv/dist/2020.js';
import AjvDraft07 from 'ajv';

const PREFIX = 'TOONBAKE_';
const here = path.dirname(fileURLToPath(import.meta.url));

function usage(message) {
  if (message) process.stderr.write(`validate_extensions.mjs: ${message}\n`);
  process.stderr.write('usage: node tests/validate_extensions.mjs [--schemas DIR] [--expect-all] FILE...\n');
  process.exit(2);
}

function fatal(message) {
  process.stderr.write(`validate_extensions.mjs: ${message}\n`);
  process.exit(2);
}

function parseArgs(argv) {
  const opts = { schemas: path.join(here, '..', 'docs', 'extensions'), expectAll: false, files: [] };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--') {
      opts.files.push(...argv.slice(i + 1));
      break;
    } else if (a === '--schemas') {
      if (i + 1 >= argv.length) usage('--schemas needs a directory');
      opts.schemas = argv[++i];
    } else if (a.startsWith('--schemas=')) {
      opts.schemas = a.slice('--schemas='.length);
    } else if (a === '--expect-all') {
      opts.expectAll = true;
    } else if (a === '-h' || a === '--help') {
      usage();
    } else if (a.startsWith('--')) {
      usage(`unknown option ${a}`);
    } else {
      opts.files.push(a);
    }
  }
  if (opts.files.length === 0) usage('no input files');
  return opts;
}

// name -> { file, validate }
function loadSchemas(dir) {
  let entries;
  try {
    entries = fs.readdirSync(dir).filter((f) => f.endsWith('.schema.json')).sort();
  } catch (e) {
    fatal(`cannot read schema directory ${dir}: ${e.message}`);
  }
  // Strict, so that a typo in a schema is an error, not a keyword silently ignored; open
  // tuples (prefixItems followed by items, as in TOONBAKE_lod's levels) are intended.
  const ajvOptions = { allErrors: true, strict: true, strictTuples: false };
  const ajv2020 = new Ajv2020(ajvOptions);
  const ajv07 = new AjvDraft07(ajvOptions);
  const schemas = new Map();
  for (const f of entries) {
    const file = path.join(dir, f);
    let schema;
    try {
      schema = JSON.parse(fs.readFileSync(file, 'utf8'));
    } catch (e) {
      fatal(`${file}: ${e.message}`);
    }
    const name = typeof schema.title === 'string' ? schema.title : f.slice(0, -'.schema.json'.length);
    if (!name.startsWith(PREFIX)) fatal(`${file}: title ${JSON.stringify(name)} is not a ${PREFIX}* extension name`);
    if (schemas.has(name)) fatal(`${file}: a second schema for ${name}`);
    const draft = String(schema.$schema || '');
    const ajv = draft.includes('2020-12') ? ajv2020 : draft.includes('draft-07') ? ajv07 : null;
    if (!ajv) fatal(`${file}: $schema must be draft 2020-12 or draft-07, got ${JSON.stringify(draft)}`);
    try {
      schemas.set(name, { file, validate: ajv.compile(schema) });
    } catch (e) {
      fatal(`${file}: ${e.message}`);
    }
  }
  if (schemas.size === 0) fatal(`no *.schema.json in ${dir}`);
  return schemas;
}

// The glTF JSON of a .gltf, .glb or .vrm file.
function readGltfJson(file) {
  const bytes = fs.readFileSync(file);
  if (bytes.length >= 4 && bytes.toString('latin1', 0, 4) === 'glTF') {
    if (bytes.length < 20) throw new Error('GLB shorter than its header and first chunk header');
    const version = bytes.readUInt32LE(4);
    if (version !== 2) throw new Error(`GLB version ${version}, expected 2`);
    const chunkLength = bytes.readUInt32LE(12);
    const chunkType = bytes.readUInt32LE(16);
    if (chunkType !== 0x4e4f534a) throw new Error('first GLB chunk is not JSON');
    if (20 + chunkLength > bytes.length) throw new Error('GLB JSON chunk runs past the end of the file');
    return JSON.parse(bytes.toString('utf8', 20, 20 + chunkLength));
  }
  return JSON.parse(bytes.toString('utf8'));
}

const escapePointer = (key) => String(key).replace(/~/g, '~0').replace(/\//g, '~1');

// Calls visit(name, value, pointer) for every TOONBAKE_* member of every "extensions" object.
function findExtensions(value, pointer, visit) {
  if (Array.isArray(value)) {
    value.forEach((v, i) => findExtensions(v, `${pointer}/${i}`, visit));
    return;
  }
  if (value === null || typeof value !== 'object') return;
  for (const [key, child] of Object.entries(value)) {
    const p = `${pointer}/${escapePointer(key)}`;
    if (key === 'extras') continue; // application data, not glTF extensions
    if (key === 'extensions' && child !== null && typeof child === 'object' && !Array.isArray(child)) {
      for (const [name, ext] of Object.entries(child))
        if (name.startsWith(PREFIX)) visit(name, ext, `${p}/${escapePointer(name)}`);
    }
    findExtensions(child, p, visit);
  }
}

function describe(error) {
  switch (error.keyword) {
    case 'additionalProperties':
      return `unexpected property ${JSON.stringify(error.params.additionalProperty)}`;
    case 'required':
      return `missing required property ${JSON.stringify(error.params.missingProperty)}`;
    case 'enum':
      return `${error.message} (${error.params.allowedValues.map((v) => JSON.stringify(v)).join(', ')})`;
    case 'const':
      return `must be ${JSON.stringify(error.params.allowedValue)}`;
    default:
      return error.message;
  }
}

function main() {
  const opts = parseArgs(process.argv.slice(2));
  const schemas = loadSchemas(opts.schemas);
  const counts = new Map([...schemas.keys()].map((name) => [name, 0]));
  const problems = [];
  let validated = 0;
  for (const file of opts.files) {
    const label = path.basename(file);
    let doc;
    try {
      doc = readGltfJson(file);
    } catch (e) {
      problems.push(`${label}: cannot read glTF JSON: ${e.message}`);
      continue;
    }
    for (const list of ['extensionsUsed', 'extensionsRequired'])
      if (Array.isArray(doc[list]))
        doc[list].forEach((name, i) => {
          if (typeof name === 'string' && name.startsWith(PREFIX) && !schemas.has(name))
            problems.push(`${label}: /${list}/${i}: no schema for ${name} in ${opts.schemas}`);
        });
    findExtensions(doc, '', (name, ext, pointer) => {
      const schema = schemas.get(name);
      if (!schema) {
        problems.push(`${label}: ${pointer}: no schema for ${name} in ${opts.schemas}`);
        return;
      }
      validated++;
      counts.set(name, counts.get(name) + 1);
      if (!schema.validate(ext))
        for (const error of schema.validate.errors)
          problems.push(`${label}: ${pointer}${error.instancePath}: ${describe(error)}`);
    });
  }
  if (opts.expectAll)
    for (const [name, n] of counts)
      if (n === 0) problems.push(`${path.basename(schemas.get(name).file)}: --expect-all: no ${name} object in any input file`);
  for (const line of problems) process.stdout.write(`${line}\n`);
  const perName = [...counts].map(([name, n]) => `${name} ${n}`).join(', ');
  process.stdout.write(
    `validate_extensions: ${validated} TOONBAKE_* objects validated in ${opts.files.length} file(s) (${perName}); ` +
      `${problems.length} problem(s)\n`,
  );
  process.exit(problems.length ? 1 : 0);
}

main();
