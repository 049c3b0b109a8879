// Hostile glTF files in the wasm module (issue 17). The wasm stack is far
// smaller than a native one and an overflow there corrupts memory instead of
// trapping, so deep node trees and deep JSON must never recurse: each file
// either loads or is refused with the CLI's one-line message, and the same
// module instance goes on working.
//   node --test tests/node/hostile.test.mjs
import { test, describe, before } from 'node:test';
import assert from 'node:assert/strict';
import { createRemesher, wasmAvailable } from './wasm_module.mjs';
import { chain, glb, gltf, nestedArrays, sharedDag, sphereTriangles, wideAndDeep, withAsset } from './hostile_gltf.mjs';

const noWasm = wasmAvailable() ? false : 'web/wasm/aniso_quad.{js,wasm} missing: run scripts/build_wasm.sh';
const octahedron = `v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n`;

describe('wasm module: hostile glTF files', { skip: noWasm, timeout: 300_000 }, () => {
  let r;
  let baseline;
  before(async () => {
    r = await createRemesher();
    r.load(new TextEncoder().encode(octahedron), 'octa.obj');
    baseline = r.remesh({ targetVertices: 100 }).output;
  });

  // The module still loads and remeshes exactly as before.
  function stillWorks() {
    r.load(new TextEncoder().encode(octahedron), 'octa.obj');
    assert.deepEqual(r.remesh({ targetVertices: 100 }).output, baseline);
  }

  for (const depth of [10, 10_000, 100_000]) {
    test(`a chain of ${depth} nodes loads (.gltf and .glb)`, () => {
      for (const [name, bytes] of [
        [`chain${depth}.gltf`, gltf(chain(depth))],
        [`chain${depth}.glb`, glb(chain(depth))],
      ]) {
        const s = r.load(bytes, name);
        assert.equal(s.name, name);
        assert.equal(s.input.raw_faces, sphereTriangles);
        assert.equal(s.input.components, 1);
      }
      if (depth === 100_000) {
        const stats = r.remesh({ targetVertices: 300 });
        assert.ok(stats.output.vertices > 100, `${stats.output.vertices} vertices`);
      }
    });
  }

  test('a wide and deep tree loads every instance', () => {
    const s = r.load(gltf(wideAndDeep(20, 5000)), 'forest.gltf');
    assert.equal(s.input.raw_faces, 20 * sphereTriangles);
    assert.equal(s.input.components, 20);
  });

  test('nodes shared exponentially often are refused, not walked', () => {
    // 2^40 paths: the instance budget ends the walk...
    let t0 = Date.now();
    assert.throws(() => r.load(gltf(sharedDag(40, { mesh: false })), 'dag.gltf'), {
      name: 'ResourceLimitError',
      message: /^dag\.gltf: the scene expands to more than 2000000 node and primitive instances/,
    });
    assert.ok(Date.now() - t0 < 20_000);
    // ...and with a mesh at the end, the instanced triangles stop at what the
    // wasm heap could remesh, long before the 50 M triangle limit.
    t0 = Date.now();
    assert.throws(() => r.load(gltf(sharedDag(40)), 'dag.gltf'), {
      name: 'ResourceLimitError',
      message: /^dag\.gltf: \d+ triangles need about \d+ MB, more than the limit of 3072 MB$/,
    });
    assert.ok(Date.now() - t0 < 10_000, `${Date.now() - t0} ms`);
    stillWorks();
  });

  test('JSON nested 100 000 deep is refused before any recursive parser', () => {
    for (const depth of [100, 10_000, 100_000]) {
      assert.throws(() => r.load(gltf(chain(1), { rawTail: `,"extras":${nestedArrays(depth)}` }), 'deep.gltf'), {
        name: 'InvalidInputError',
        message: /^deep\.gltf: JSON nested more than 64 levels deep$/,
      });
    }
    assert.throws(() => r.load(new TextEncoder().encode(nestedArrays(100_000)), 'arrays.gltf'), {
      message: /^arrays\.gltf: JSON nested more than 64 levels deep$/,
    });
    // At the bound it loads (root object + 63 arrays).
    assert.equal(r.load(gltf(chain(1), { rawTail: `,"extras":${nestedArrays(63)}` }), 'ok.gltf').input.raw_faces, sphereTriangles);
    stillWorks();
  });

  test('asset.version other than 2.x and a higher minVersion are refused', () => {
    assert.throws(() => r.load(gltf(withAsset({ version: '7.0' })), 'v7.gltf'), {
      name: 'InvalidInputError',
      message: /^v7\.gltf: glTF version 7\.0 is not supported \(this reader reads glTF 2\.x\)$/,
    });
    assert.throws(() => r.load(glb(withAsset({ version: '1.0' })), 'v1.glb'), { message: /^v1\.glb: glTF version 1\.0/ });
    assert.throws(() => r.load(gltf(withAsset({ version: '2.0', minVersion: '2.1' })), 'min.gltf'), {
      message: /^min\.gltf: requires glTF 2\.1 \(asset\.minVersion\); this reader reads glTF 2\.0$/,
    });
    assert.equal(r.load(gltf(withAsset({ version: '2.1' })), 'v21.gltf').input.raw_faces, sphereTriangles);
    stillWorks();
  });

  test('a million empty nodes are refused by their memory, quickly', () => {
    const t0 = Date.now();
    const text = `{"asset":{"version":"2.0"},"nodes":[${'{},'.repeat(3_000_000)}{}]}`;
    assert.throws(() => r.load(new TextEncoder().encode(text), 'many.gltf'), {
      name: 'ResourceLimitError',
      message: /^many\.gltf: the glTF JSON holds too many objects to parse within the limit of 1024 MB \(at least \d+ nodes\)$/,
    });
    assert.ok(Date.now() - t0 < 20_000);
    stillWorks();
  });
});
