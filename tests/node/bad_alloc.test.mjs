// A real allocation failure in the wasm module (issue 8: "the wasm build
// reports bad_alloc as an error message, and the worker survives it").
//   node --test tests/node/bad_alloc.test.mjs
// The module grows its heap up to MAXIMUM_MEMORY (4 GB) with ABORTING_MALLOC=0,
// so at the limit malloc returns null, operator new throws std::bad_alloc and
// the bindings report it. No stub: a remesh of a small mesh for 10^8 target
// vertices, with the memory guard's limit raised past the heap, refines the
// mesh until the heap is full (a few seconds). The same module instance must
// then give exactly the results it gave before the failure.
import { test, describe, before } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import path from 'node:path';
import { createRemesher, repoRoot, wasmAvailable } from './wasm_module.mjs';

const noWasm = wasmAvailable() ? false : 'web/wasm/aniso_quad.{js,wasm} missing: run scripts/build_wasm.sh';

const octahedron = `v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n`;
const bytes = (s) => new TextEncoder().encode(s);
const sphereFile = path.join(repoRoot, 'models', 'sphere.obj');
const MB = 2 ** 20;

// What a run leaves to compare: counts and the result's arrays.
function snapshot(r, stats) {
  const res = r.result();
  return {
    input: stats.input,
    output: ['vertices', 'faces', 'quads', 'triangles', 'other_polygons', 'nonmanifold_edges'].map((k) => stats.output[k]),
    dense: stats.dense.lines,
    positions: Array.from(res.positions),
    faceIndices: Array.from(res.faceIndices),
  };
}

describe('wasm module: std::bad_alloc at the 4 GB heap limit', { skip: noWasm, timeout: 300_000 }, () => {
  let r;
  const baseline = {};
  before(async () => {
    r = await createRemesher();
    r.load(bytes(octahedron), 'octa.obj');
    baseline.octa = snapshot(r, r.remesh({ targetVertices: 100 }));
    r.load(fs.readFileSync(sphereFile), 'sphere.obj');
    baseline.sphere = snapshot(r, r.remesh({ targetVertices: 500 }));
  });

  test('the memory guard refuses the huge request before any work', () => {
    r.load(bytes(octahedron), 'octa.obj');
    const heap = r.module.HEAP8.length;
    assert.throws(() => r.remesh({ targetVertices: 1e8 }), (e) => {
      assert.equal(e.name, 'ResourceLimitError');
      assert.match(e.message, /^octa\.obj: .*need about \d+ MB, more than the limit of \d+ MB/);
      return true;
    });
    assert.ok(r.module.HEAP8.length - heap < 64 * MB, 'the guard allocated nothing large');
  });

  test('past the guard the heap fills up and bad_alloc comes back as a named error, not an abort', () => {
    r.load(bytes(octahedron), 'octa.obj');
    const t0 = performance.now();
    let error = null;
    try {
      r.remesh({ targetVertices: 1e8, maxMemoryMb: 1e9 });
    } catch (e) {
      error = e;
    }
    const ms = performance.now() - t0;
    const heapMb = r.module.HEAP8.length / MB;
    assert.ok(error, 'the run failed');
    // An abort or trap would be a RuntimeError / WebAssembly.RuntimeError, not ours.
    assert.equal(error.name, 'ResourceLimitError', `${error.name}: ${error.message}`);
    assert.equal(error.message, 'octa.obj: out of memory (the WebAssembly heap is limited to 4096 MB); try a smaller model or a lower target');
    // A genuine failure at the heap's limit, not the guard's estimate: the
    // heap is past half its limit, where the next doubling of a large array
    // (how the working mesh grows) no longer fits.
    assert.ok(heapMb > 2048, `heap grew to ${heapMb.toFixed(0)} MB before failing`);
    console.log(`# bad_alloc after ${ms.toFixed(0)} ms with a ${heapMb.toFixed(0)} MB heap: "${error.message}"`);
  });

  test('the same module instance then remeshes and loads exactly as before', () => {
    // The mesh loaded before the failure is still there.
    assert.equal(r.summary().name, 'octa.obj');
    assert.deepEqual(snapshot(r, r.remesh({ targetVertices: 100 })), baseline.octa, 'octahedron result as before the failure');
    r.load(fs.readFileSync(sphereFile), 'sphere.obj');
    assert.deepEqual(snapshot(r, r.remesh({ targetVertices: 500 })), baseline.sphere, 'sphere result as before the failure');
    // Retarget and export work too.
    const re = r.retarget(300);
    assert.equal(re.output.target_vertices, 300);
    const obj = new TextDecoder().decode(r.exportMesh('obj'));
    assert.equal(obj.split('\n').filter((l) => l.startsWith('v ')).length, re.output.vertices);
  });

  test('a second allocation failure is reported the same way', () => {
    r.load(bytes(octahedron), 'octa2.obj');
    assert.throws(() => r.remesh({ targetVertices: 1e8, maxMemoryMb: 1e9 }), {
      name: 'ResourceLimitError',
      message: /^octa2\.obj: out of memory/,
    });
    r.load(bytes(octahedron), 'octa.obj');
    assert.deepEqual(snapshot(r, r.remesh({ targetVertices: 100 })), baseline.octa);
  });

  test('maxMemoryMb is validated', () => {
    assert.throws(() => r.remesh({ maxMemoryMb: 0 }), { name: 'InvalidInputError', message: /max_memory_mb/ });
    assert.throws(() => r.remesh({ maxMemoryMb: 'lots' }), { name: 'InvalidInputError' });
  });
});
