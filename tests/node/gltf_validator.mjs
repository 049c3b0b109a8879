// The Khronos glTF-Validator (npm gltf-validator, a dev dependency of web/,
// installed by scripts/setup.sh --web; no network at test time) over bytes
// our code wrote: valid glTF 2.0 means 0 errors and 0 warnings.
import assert from 'node:assert/strict';
import path from 'node:path';
import { createRequire } from 'node:module';
import { repoRoot } from './wasm_module.mjs';

const require = createRequire(path.join(repoRoot, 'web', 'package.json'));
const validator = require('gltf-validator');

/** The validator's report of `bytes` (.gltf JSON or .glb); `uri` names it in messages. */
export function validate(bytes, uri) {
  return validator.validateBytes(new Uint8Array(bytes), {
    uri,
    maxIssues: 50,
    // Our files carry no external resources; a request for one is a failure.
    externalResourceFunction: (u) => Promise.reject(new Error(`unexpected external resource ${u}`)),
  });
}

/** Fails unless the validator finds 0 errors and 0 warnings. Returns the report. */
export async function assertValidGltf(bytes, uri) {
  const report = await validate(bytes, uri);
  const problems = report.issues.messages
    .filter((m) => m.severity <= 1)
    .map((m) => `${m.code} ${m.pointer ?? ''}: ${m.message}`);
  assert.equal(report.issues.numErrors, 0, `${uri}: ${problems.join('; ')}`);
  assert.equal(report.issues.numWarnings, 0, `${uri}: ${problems.join('; ')}`);
  return report;
}
