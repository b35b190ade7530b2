// Runs the Khronos glTF-Validator over each file given on the command line and prints one
// JSON line per file:
//   {"file": ..., "errors": N, "warnings": N, "codes": {"E:CODE": count, "W:CODE": count}}
// External resources (buffers, images) are read from the file's own folder, so `.gltf`
// files with sibling `.bin`/image files are validated completely.
// A file that cannot be read or parsed at all gets "fatal" with the reason and counts as one
// error ("E:FATAL"); the exit status is 1 when any file was fatal, 2 on bad usage.
//
// Usage: node validate.mjs FILE...

import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

// Severity numbers of the validator's report, mapped to the prefixes the corpus manifest
// uses. Infos and hints are not counted: the manifest records errors and warnings only.
const SEVERITY_PREFIX = { 0: 'E', 1: 'W' };

function resourceLoader(file) {
  const dir = path.dirname(path.resolve(file));
  return async (uri) => {
    // URIs in glTF are percent-encoded relative references; the file system wants the
    // decoded name.
    const target = path.resolve(dir, decodeURIComponent(uri));
    return new Uint8Array(await readFile(target));
  };
}

function countCodes(messages) {
  const codes = {};
  for (const m of messages) {
    const prefix = SEVERITY_PREFIX[m.severity];
    if (prefix === undefined) continue;
    const key = `${prefix}:${m.code}`;
    codes[key] = (codes[key] ?? 0) + 1;
  }
  // Sorted keys keep the output stable from run to run.
  return Object.fromEntries(Object.entries(codes).sort(([a], [b]) => a.localeCompare(b)));
}

async function validateFile(file) {
  const bytes = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(bytes, {
    uri: path.basename(file),
    maxIssues: 0, // unlimited: the counts must be complete
    writeTimestamp: false,
    externalResourceFunction: resourceLoader(file),
  });
  const issues = report.issues ?? {};
  return {
    file,
    errors: issues.numErrors ?? 0,
    warnings: issues.numWarnings ?? 0,
    codes: countCodes(issues.messages ?? []),
  };
}

async function main(files) {
  if (files.length === 0) {
    console.error('usage: node validate.mjs FILE...');
    return 2;
  }
  let status = 0;
  for (const file of files) {
    let line;
    try {
      line = await validateFile(file);
    } catch (error) {
      status = 1;
      line = { file, errors: 1, warnings: 0, codes: { 'E:FATAL': 1 }, fatal: String(error) };
    }
    console.log(JSON.stringify(line));
  }
  return status;
}

process.exitCode = await main(process.argv.slice(2));
