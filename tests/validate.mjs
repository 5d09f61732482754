#!/usr/bin/env node
// Validate glTF 2.0 / GLB files with the Khronos glTF-Validator (npm `gltf-validator`,
// pinned in tests/package-lock.json; run `npm ci` in tests/ first).
//
//   node tests/validate.mjs [--ignore CODE,CODE] FILE...
//
// Prints one JSON line per file:
//   {"file":..., "numErrors":N, "numWarnings":N, "errors":[{"code","pointer","message"}, ...]}
// `errors` holds at most 20 error-severity messages. Codes named with --ignore are left out of
// numErrors, errors and numWarnings (ignored errors are counted in "ignoredErrors", a field
// present only when --ignore is given).
// External resources (.bin, images) are read from the asset's own directory only: an absolute
// path, or one that resolves (symlinks followed) outside that directory, is refused and the
// validator reports an IO_ERROR. URIs with a scheme (http:, file:) are not fetched and not
// counted as errors, as in the validator's own CLI (it warns NON_RELATIVE_URI). data: URIs
// are decoded by the validator itself.
//
// Exit code: 0 if every file has 0 errors, 1 otherwise, 2 on usage error.

import fs from 'node:fs/promises';
import { realpathSync } from 'node:fs';
import path from 'node:path';
import * as validator from 'gltf-validator';

const MAX_LISTED_ERRORS = 20;
const SEVERITY_ERROR = 0;
const SEVERITY_WARNING = 1;
// The JS validator API cannot be told to skip a resource (it wants bytes or a rejection), but
// the validator's own CLI and its test reports leave non-relative URIs (http:, file:, ...)
// unfetched: the validator already warns NON_RELATIVE_URI for them. We reject those with this
// marker and drop the resulting IO_ERROR, so our counts match the reference reports.
const NOT_FETCHED = '[validate.mjs: non-relative URI not fetched]';

function usage(message) {
  if (message) process.stderr.write(`validate.mjs: ${message}\n`);
  process.stderr.write('usage: node tests/validate.mjs [--ignore CODE,CODE] FILE...\n');
  process.exit(2);
}

function parseArgs(argv) {
  const files = [];
  const ignore = new Set();
  let ignoreGiven = false;
  const addCodes = (list) => {
    ignoreGiven = true;
    for (const code of list.split(',')) {
      const c = code.trim();
      if (c) ignore.add(c);
    }
  };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    if (a === '--') {
      files.push(...argv.slice(i + 1));
      break;
    } else if (a === '--ignore') {
      if (i + 1 >= argv.length) usage('--ignore needs a comma-separated list of issue codes');
      addCodes(argv[++i]);
    } else if (a.startsWith('--ignore=')) {
      addCodes(a.slice('--ignore='.length));
    } else if (a === '-h' || a === '--help') {
      usage();
    } else if (a.startsWith('-') && a !== '-') {
      usage(`unknown option ${a}`);
    } else {
      files.push(a);
    }
  }
  if (files.length === 0) usage('no input files');
  return { files, ignore, ignoreGiven };
}

// True if `target` is `dir` itself or lies inside it.
function isInside(dir, target) {
  const rel = path.relative(dir, target);
  return rel === '' || (!rel.startsWith('..') && !path.isAbsolute(rel));
}

// Loader for external resources, confined to the asset's directory.
function makeResourceLoader(assetPath) {
  const dir = path.dirname(path.resolve(assetPath));
  let realDir;
  try {
    realDir = realpathSync(dir);
  } catch {
    realDir = dir;
  }
  return async (uri) => {
    if (/^[a-zA-Z][a-zA-Z0-9+.-]*:/.test(uri)) {
      throw new Error(`${NOT_FETCHED} ${uri}`);
    }
    let decoded;
    try {
      decoded = decodeURIComponent(uri);
    } catch {
      throw new Error(`malformed URI: ${uri}`);
    }
    if (path.isAbsolute(decoded) || decoded.includes('\0')) {
      throw new Error(`refusing absolute path: ${uri}`);
    }
    const target = path.resolve(dir, decoded);
    if (!isInside(dir, target)) {
      throw new Error(`refusing path outside the asset's directory: ${uri}`);
    }
    // Follow symlinks before the final check so a link cannot lead outside either.
    let real;
    try {
      real = realpathSync(target);
    } catch (e) {
      throw new Error(`cannot open ${uri}: ${e.code || e.message}`);
    }
    if (!isInside(realDir, real)) {
      throw new Error(`refusing path outside the asset's directory: ${uri}`);
    }
    return new Uint8Array(await fs.readFile(real));
  };
}

function formatFor(file) {
  const ext = path.extname(file).toLowerCase();
  if (ext === '.glb' || ext === '.vrm') return 'glb';
  if (ext === '.gltf') return 'gltf';
  return undefined; // let the validator detect it from the first byte
}

async function validateFile(file, ignore, ignoreGiven) {
  const line = { file, numErrors: 0, numWarnings: 0, errors: [] };
  if (ignoreGiven) line.ignoredErrors = 0;
  let bytes;
  try {
    bytes = new Uint8Array(await fs.readFile(file));
  } catch (e) {
    line.numErrors = 1;
    line.errors.push({ code: 'FILE_READ_ERROR', pointer: null, message: String(e.message || e) });
    return line;
  }
  let report;
  try {
    report = await validator.validateBytes(bytes, {
      uri: path.basename(file),
      format: formatFor(file),
      maxIssues: 0, // unlimited: we count errors ourselves after filtering --ignore codes
      writeTimestamp: false,
      externalResourceFunction: makeResourceLoader(file),
    });
  } catch (e) {
    // The validator rejects when its arguments are bad or it cannot tell the format.
    line.numErrors = 1;
    line.errors.push({ code: 'VALIDATOR_FAILED', pointer: null, message: String(e && e.message ? e.message : e) });
    return line;
  }
  for (const m of report.issues.messages) {
    if (m.code === 'IO_ERROR' && typeof m.message === 'string' && m.message.includes(NOT_FETCHED)) {
      continue;
    }
    if (m.severity === SEVERITY_ERROR) {
      if (ignore.has(m.code)) {
        line.ignoredErrors++;
        continue;
      }
      line.numErrors++;
      if (line.errors.length < MAX_LISTED_ERRORS) {
        line.errors.push({ code: m.code, pointer: m.pointer ?? null, message: m.message });
      }
    } else if (m.severity === SEVERITY_WARNING && !ignore.has(m.code)) {
      line.numWarnings++;
    }
  }
  // With maxIssues 0 nothing is truncated; if it ever were, trust the validator's totals.
  if (report.issues.truncated && ignore.size === 0) {
    line.numErrors = Math.max(line.numErrors, report.issues.numErrors);
    line.numWarnings = Math.max(line.numWarnings, report.issues.numWarnings);
  }
  return line;
}

// `validate.mjs ... | head` should stop quietly, not throw EPIPE.
process.stdout.on('error', (e) => {
  if (e.code === 'EPIPE') process.exit(process.exitCode ?? 1);
  throw e;
});

const { files, ignore, ignoreGiven } = parseArgs(process.argv.slice(2));
let failed = false;
for (const file of files) {
  const line = await validateFile(file, ignore, ignoreGiven);
  if (line.numErrors > 0) failed = true;
  process.stdout.write(JSON.stringify(line) + '\n');
}
process.exitCode = failed ? 1 : 0;
