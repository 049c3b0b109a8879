// Our glTF and GLB output is valid glTF 2.0 (issue 17): the Khronos validator
// reports 0 errors and 0 warnings on every file the native CLI and the wasm
// module's export write, in both modes, for closed, bounded and multi-part
// models. (The page's and the component's exports are checked in web/test.)
//   node --test tests/node/gltf_validator.test.mjs
import { test, describe, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { createRemesher, repoRoot, wasmAvailable } from './wasm_module.mjs';
import { assertValidGltf, validate } from './gltf_validator.mjs';

const cli = [process.env.ANISOQUAD, path.join(repoRoot, 'build-web', 'cli', 'anisoquad'), path.join(repoRoot, 'build', 'cli', 'anisoquad')]
  .filter(Boolean)
  .find((p) => fs.existsSync(p));
const noWasm = wasmAvailable() ? false : 'web/wasm/aniso_quad.{js,wasm} missing: run scripts/build_wasm.sh';
// Shipped models: closed (torus), with boundaries (cylinder), and two parts
// in one file (two cylinders, made below).
const models = ['torus.obj', 'cylinder.obj'].map((m) => path.join(repoRoot, 'models', m));
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-validator-'));
const twoParts = path.join(tmp, 'two-parts.obj');
{
  const text = fs.readFileSync(models[1], 'utf8');
  const verts = text.split('\n').filter((l) => l.startsWith('v ')).length;
  const moved = text
    .split('\n')
    .map((l) => (l.startsWith('v ') ? l.replace(/^v (\S+)/, (_, x) => `v ${Number(x) + 5}`) : l.startsWith('f ') ? 'f ' + l.slice(2).trim().split(/\s+/).map((c) => parseInt(c, 10) + verts).join(' ') : ''))
    .filter(Boolean);
  fs.writeFileSync(twoParts, text + '\n' + moved.join('\n') + '\n');
}

after(() => fs.rmSync(tmp, { recursive: true, force: true }));

describe('gltf-validator', () => {
  test('it does find errors (a broken file is not reported valid)', async () => {
    const report = await validate(new TextEncoder().encode('{"asset":{"version":"7.0"},"accessors":[{"count":0}]}'), 'broken.gltf');
    assert.ok(report.issues.numErrors > 0);
  });
});

// Each model in one mode on each path: both modes on both paths, in seconds.
const cases = [
  [models[0], 'anisotropic', 'uniform'],
  [models[1], 'uniform', 'anisotropic'],
  [twoParts, 'anisotropic', 'uniform'],
];

describe('native CLI output is valid glTF 2.0', { skip: cli ? false : 'native anisoquad not built' }, () => {
  for (const [model, mode] of cases)
    test(`${path.basename(model)} ${mode}`, async () => {
      for (const ext of ['glb', 'gltf']) {
        const out = path.join(tmp, `${path.basename(model, '.obj')}-${mode}.${ext}`);
        execFileSync(cli, [model, '-o', out, '--target-vertices', '400', '--mode', mode, '--quiet']);
        await assertValidGltf(fs.readFileSync(out), path.basename(out));
      }
    });
});

describe('wasm export is valid glTF 2.0', { skip: noWasm }, () => {
  let r;
  before(async () => {
    r = await createRemesher();
  });
  for (const [model, , mode] of cases)
    test(`${path.basename(model)} ${mode}`, async () => {
      r.load(new Uint8Array(fs.readFileSync(model)), path.basename(model));
      r.remesh({ targetVertices: 400, mode });
      for (const format of ['glb', 'gltf']) await assertValidGltf(r.exportMesh(format), `${path.basename(model)}.${format}`);
      // After a retarget too (the slider's path).
      r.retarget(250);
      await assertValidGltf(r.exportMesh('glb'), `${path.basename(model)}-250.glb`);
    });
});
