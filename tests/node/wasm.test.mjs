// Node tests of the wasm module (web/wasm/aniso_quad.js): the embind API on
// generated input, error handling, and the same results as the native
// command-line tool on the real models of ../shared/models.
//   node --test tests/node/
// Environment: AQ_SHARED_MODELS (models folder, default ../shared/models),
// ANISOQUAD (native CLI; default build-web/cli/anisoquad or build/cli/anisoquad),
// AQ_WASM_DIR (default web/wasm).
import { test, describe, before } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { createRemesher, repoRoot, wasmAvailable } from './wasm_module.mjs';

const modelsDir = process.env.AQ_SHARED_MODELS || path.resolve(repoRoot, '..', 'shared', 'models');
const cliCandidates = [
  process.env.ANISOQUAD,
  path.join(repoRoot, 'build-web', 'cli', 'anisoquad'),
  path.join(repoRoot, 'build', 'cli', 'anisoquad'),
].filter(Boolean);
const cli = cliCandidates.find((p) => fs.existsSync(p));
// Small and medium real models: every stage runs in a few seconds each.
const realModels = (process.env.AQ_NODE_MODELS || 'suzanne.obj,spot.obj,fandisk.obj,teapot.obj').split(',');
const target = Number(process.env.AQ_NODE_TARGET || 1000);

const noWasm = wasmAvailable() ? false : 'web/wasm/aniso_quad.{js,wasm} missing: run scripts/build_wasm.sh';

// A closed octahedron as OBJ text.
const octahedron = `v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1
f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n`;
const bytes = (s) => new TextEncoder().encode(s);

describe('wasm module', { skip: noWasm }, () => {
  let r;
  before(async () => {
    r = await createRemesher();
  });

  test('loads an OBJ from bytes and reports a summary', () => {
    const s = r.load(bytes(octahedron), 'octa.obj');
    assert.equal(s.name, 'octa.obj');
    assert.equal(s.vertices, 6);
    assert.equal(s.faces, 8);
    assert.equal(s.input.euler_characteristic, 2);
    assert.equal(s.input.components, 1);
    assert.ok(Math.abs(s.bbox.diagonal - Math.sqrt(12)) < 1e-9);
    const input = r.input();
    assert.ok(input.positions instanceof Float64Array);
    assert.equal(input.positions.length, 18);
    assert.ok(input.triangles instanceof Int32Array);
    assert.equal(input.triangles.length, 24);
  });

  test('a part 1000 units from the origin keeps its precision in the buffers', () => {
    // 10⁻³ wide: floats 1000 units out resolve 6·10⁻⁵, 6 % of it.
    const at = (x) => 1000 + 1e-3 * x;
    const far = octahedron.replace(/^v (\S+) (\S+) (\S+)$/gm, (_, x, y, z) => `v ${at(+x)} ${at(+y)} ${at(+z)}`);
    r.load(bytes(far), 'far.obj');
    const p = r.input().positions;
    assert.ok(p instanceof Float64Array);
    const want = [at(1), at(0), at(0)];
    let found = false;
    for (let i = 0; i < p.length; i += 3)
      found ||= Math.abs(p[i] - want[0]) < 1e-12 && Math.abs(p[i + 1] - want[1]) < 1e-12 && Math.abs(p[i + 2] - want[2]) < 1e-12;
    assert.ok(found, 'the vertex (1, 0, 0) of the octahedron, exactly');
    r.remesh({ targetVertices: 100 });
    const q = r.result().positions;
    assert.ok(q instanceof Float64Array);
    for (let i = 0; i < q.length; ++i) assert.ok(Math.abs(q[i] - 1000) <= 1.01e-3, `result coordinate ${q[i]}`);
    const distinct = new Set(Array.from(q, (x) => Math.round((x - 1000) * 1e9)));
    assert.ok(distinct.size > 20, `${distinct.size} distinct coordinates`);
  });

  test('remesh returns statistics of the DESIGN.md shape and typed-array buffers', () => {
    const progress = [];
    r.onProgress((stage, fraction) => {
      progress.push([stage, fraction]);
      return true;
    });
    r.load(bytes(octahedron), 'octa.obj');
    const stats = r.remesh({ targetVertices: 100 });
    r.onProgress(null);
    for (const key of ['input', 'dense', 'eliminated_lines', 'singularities', 'output', 'error', 'timings_ms', 'peak_memory_mb'])
      assert.ok(key in stats, `stats has ${key}`);
    for (const key of ['vertices', 'faces', 'quads', 'triangles', 'other_polygons', 'boundary_edges', 'nonmanifold_edges'])
      assert.equal(typeof stats.output[key], 'number', `output.${key}`);
    const res = r.result();
    assert.equal(res.positions.length, stats.output.vertices * 3);
    assert.equal(res.faceOffsets.length, stats.output.faces + 1);
    assert.equal(res.faceOffsets[res.faceOffsets.length - 1], res.faceIndices.length);
    // Fan triangulation: a polygon of n corners gives n-2 triangles.
    let tris = 0;
    for (let f = 0; f < stats.output.faces; ++f) tris += res.faceOffsets[f + 1] - res.faceOffsets[f] - 2;
    assert.equal(res.triangles.length, tris * 3);
    assert.equal(res.triangleFaceSizes.length, tris);
    assert.ok(res.triangleRepaired instanceof Uint8Array);
    assert.equal(res.triangleRepaired.length, tris);
    for (const flag of res.triangleRepaired) assert.ok(flag === 0 || flag === 1);
    for (const i of res.faceIndices) assert.ok(i >= 0 && i < stats.output.vertices);
    // Each edge once; a closed mesh has E = V + F - 2 (Euler 2).
    if (stats.output.boundary_edges === 0 && stats.output.euler_characteristic === 2)
      assert.equal(res.edges.length / 2, stats.output.vertices + stats.output.faces - 2);
    const lines = r.lines();
    assert.equal(lines.offsets.length, lines.family.length + 1);
    assert.equal(lines.kept.length, lines.family.length);
    assert.equal(lines.offsets[lines.offsets.length - 1] * 3, lines.positions.length);
    assert.ok(progress.length > 0, 'progress callback called');
    for (const [, f] of progress) assert.ok(f >= 0 && f <= 1);
  });

  test('retargetFast skips the metrics, measure() fills them, the mesh is the same', () => {
    const ellipsoid = fs.readFileSync(path.join(repoRoot, 'models', 'ellipsoid.obj'));
    r.load(new Uint8Array(ellipsoid), 'ellipsoid.obj');
    r.remesh({ targetVertices: 900 });
    const full = r.retarget(600);
    const fullResult = r.result();
    assert.equal(full.metrics_pending, false);
    assert.ok(full.error.rms > 0);
    r.retarget(900);
    const fast = r.retargetFast(600);
    assert.equal(fast.metrics_pending, true);
    assert.equal(fast.error.rms, 0);
    assert.equal(fast.output.vertices, full.output.vertices);
    assert.equal(fast.quality.quad_fraction, full.quality.quad_fraction);
    assert.deepEqual(r.result().faceIndices, fullResult.faceIndices);
    const measured = r.measure();
    assert.equal(measured.metrics_pending, false);
    assert.equal(measured.error.rms, full.error.rms);
    assert.equal(measured.quality.alignment_deg, full.quality.alignment_deg);
  });

  test('a retarget to another dense bucket remeshes and says so', () => {
    const ellipsoid = fs.readFileSync(path.join(repoRoot, 'models', 'ellipsoid.obj'));
    r.load(new Uint8Array(ellipsoid), 'ellipsoid.obj');
    r.remesh({ targetVertices: 900 });
    r.retarget(700); // the same bucket (1024): the kept sequence
    assert.equal(r.retargetRemeshed(), false);
    const low = r.retarget(300); // the bucket of 512: a fresh run, new field
    assert.equal(r.retargetRemeshed(), true);
    assert.ok(Math.abs(low.output.vertices - 300) <= 0.1 * 300, `${low.output.vertices} vertices`);
  });

  test('measure before any remesh is a named error', async () => {
    const fresh = await createRemesher();
    assert.throws(() => fresh.measure(), (e) => e.name === 'InvalidInputError');
  });

  test('singularities and cross field: Poincaré–Hopf on closed meshes', () => {
    for (const model of ['sphere.obj', 'torus.obj', 'ellipsoid.obj']) {
      const file = path.join(repoRoot, 'models', model);
      if (!fs.existsSync(file)) continue;
      r.load(fs.readFileSync(file), model);
      const stats = r.remesh({ targetVertices: 500 });
      const sing = r.singularities();
      assert.equal(sing.positions.length, 3 * stats.singularities, `${model}: one position per singularity`);
      assert.equal(sing.indices.length, stats.singularities);
      if (stats.singularities > 0) {
        const sum = sing.indices.reduce((a, b) => a + b, 0);
        assert.ok(Math.abs(sum - stats.input.euler_characteristic) < 1e-6, `${model}: indices sum to χ (${sum})`);
      }
      const field = r.field();
      if (field.family.length > 0) {
        // Two segments (one per direction of the cross) per vertex of the
        // working mesh (which refines the input), at most ~40k vertices drawn.
        assert.equal(field.family.length % 2, 0, `${model}: field segments in pairs`);
        assert.ok(field.family.length >= 2 * stats.input.vertices, `${model}: ${field.family.length} field segments`);
        assert.ok(field.family.length <= 2 * 40000 + 2, `${model}: ${field.family.length} field segments`);
        assert.deepEqual([...new Set(field.family)].sort(), [0, 1]);
      }
    }
  });

  test('a progress callback returning false cancels with CancelledError', () => {
    r.onProgress(() => false);
    try {
      assert.throws(() => r.load(bytes(octahedron), 'octa.obj'), { name: 'CancelledError' });
    } finally {
      r.onProgress(null);
    }
    r.load(bytes(octahedron), 'octa.obj');
    let calls = 0;
    r.onProgress(() => ++calls < 2);
    try {
      assert.throws(() => r.load(bytes(octahedron), 'octa2.obj'), { name: 'CancelledError' });
    } finally {
      r.onProgress(null);
    }
    assert.equal(r.summary().name, 'octa.obj', 'a cancelled load keeps the previous mesh');
  });

  test('bad files throw named errors with the CLI message and keep the previous mesh', () => {
    r.load(bytes(octahedron), 'octa.obj');
    assert.throws(() => r.load(new Uint8Array([1, 2, 3, 4]), 'bad.glb'), (e) => {
      assert.equal(e.name, 'InvalidInputError');
      assert.match(e.message, /^bad\.glb: /);
      return true;
    });
    assert.throws(() => r.load(bytes('v 0 0 0\nf 1 2 3\n'), 'broken.obj'), { name: 'InvalidInputError', message: /broken\.obj/ });
    assert.throws(() => r.load(bytes('{"asset":{"version":"2.0"},"buffers":[{"uri":"missing.bin","byteLength":4}]}'), 'ext.gltf'), { name: /Error$/ });
    assert.throws(() => r.remesh({ mode: 'bogus' }), { name: 'InvalidInputError' });
    assert.equal(r.summary().name, 'octa.obj');
    assert.equal(r.summary().vertices, 6);
  });

  test('an empty or triangle-free file is rejected, not a crash', () => {
    assert.throws(() => r.load(new Uint8Array(0), 'empty.obj'), { name: 'InvalidInputError' });
    assert.throws(() => r.load(bytes('# nothing\nv 0 0 0\n'), 'points.obj'), { name: 'InvalidInputError' });
  });

  test('export produces OBJ, glTF and GLB bytes', () => {
    r.load(bytes(octahedron), 'octa.obj');
    r.remesh({ targetVertices: 100 });
    const obj = new TextDecoder().decode(r.exportMesh('obj'));
    const v = obj.split('\n').filter((l) => l.startsWith('v ')).length;
    const f = obj.split('\n').filter((l) => l.startsWith('f ')).length;
    assert.equal(v, r.stats().output.vertices);
    assert.equal(f, r.stats().output.faces);
    const glb = r.exportMesh('glb');
    assert.equal(new TextDecoder().decode(glb.subarray(0, 4)), 'glTF');
    const gltf = JSON.parse(new TextDecoder().decode(r.exportMesh('gltf')));
    assert.equal(gltf.asset.version, '2.0');
    // Round trip: the exported OBJ loads again.
    const again = r.load(r.exportMesh('obj'), 'again.obj');
    assert.equal(again.input.raw_vertices, v);
  });

  // The octahedron as binary STL (every triangle with its own corners) and
  // as big-endian binary PLY: both load (STL by content, without extension
  // too), weld to 6 vertices, and remesh to pure quads with quadsOnly.
  function octahedronStl() {
    const v = octahedron.split('\n').filter((l) => l.startsWith('v ')).map((l) => l.split(' ').slice(1).map(Number));
    const f = octahedron.split('\n').filter((l) => l.startsWith('f ')).map((l) => l.split(' ').slice(1).map((i) => i - 1));
    const out = new DataView(new ArrayBuffer(84 + 50 * f.length));
    out.setUint32(80, f.length, true);
    f.forEach((t, i) => t.forEach((c, k) => v[c].forEach((x, j) => out.setFloat32(84 + 50 * i + 12 + 12 * k + 4 * j, x, true))));
    return { bytes: new Uint8Array(out.buffer), v, f };
  }
  test('STL and PLY load from bytes; quadsOnly gives 100 % quads', () => {
    const { bytes: stl, v, f } = octahedronStl();
    for (const name of ['octa.stl', 'octa-without-extension']) {
      const s = r.load(stl, name);
      assert.equal(s.vertices, 6, name);
      assert.equal(s.faces, 8, name);
    }
    const header = `ply\nformat binary_big_endian 1.0\nelement vertex 6\nproperty double x\nproperty double y\nproperty double z\nelement face 8\nproperty list uchar ushort vertex_indices\nend_header\n`;
    const body = new DataView(new ArrayBuffer(6 * 24 + 8 * 7));
    v.forEach((p, i) => p.forEach((x, j) => body.setFloat64(24 * i + 8 * j, x, false)));
    f.forEach((t, i) => {
      body.setUint8(144 + 7 * i, 3);
      t.forEach((c, k) => body.setUint16(144 + 7 * i + 1 + 2 * k, c, false));
    });
    const ply = new Uint8Array([...bytes(header), ...new Uint8Array(body.buffer)]);
    assert.equal(r.load(ply, 'octa.ply').faces, 8);
    const stats = r.remesh({ targetVertices: 200, quadsOnly: true });
    assert.equal(stats.output.quads_only, true);
    assert.equal(stats.output.quads, stats.output.faces);
    const sizes = r.result().faceOffsets;
    for (let i = 1; i < sizes.length; ++i) assert.equal(sizes[i] - sizes[i - 1], 4);
    assert.throws(() => r.remesh({ quadsOnly: 'yes' }), { name: 'InvalidInputError' });
    assert.equal(r.remesh({ quadsOnly: false }).output.quads_only, false);
    // A lying header: one line naming the file, the previous mesh kept.
    assert.throws(() => r.load(stl.subarray(0, 200), 'cut.stl'), { name: 'InvalidInputError', message: /^cut\.stl: truncated binary STL/ });
    assert.equal(r.summary().name, 'octa.ply');
  });

  test('a .gltf with an external .bin resolves through addResource', () => {
    // One triangle: positions float32 x 9 = 36 bytes, indices uint16 x 3 = 6 (+2 pad).
    const bin = new ArrayBuffer(44);
    new Float32Array(bin, 0, 9).set([0, 0, 0, 1, 0, 0, 0, 1, 0]);
    new Uint16Array(bin, 36, 3).set([0, 1, 2]);
    const gltf = {
      asset: { version: '2.0' },
      scenes: [{ nodes: [0] }],
      nodes: [{ mesh: 0 }],
      meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
      buffers: [{ uri: 'tri.bin', byteLength: 44 }],
      bufferViews: [
        { buffer: 0, byteOffset: 0, byteLength: 36 },
        { buffer: 0, byteOffset: 36, byteLength: 6 },
      ],
      accessors: [
        { bufferView: 0, componentType: 5126, count: 3, type: 'VEC3', min: [0, 0, 0], max: [1, 1, 0] },
        { bufferView: 1, componentType: 5123, count: 3, type: 'SCALAR' },
      ],
    };
    r.clearResources();
    assert.throws(() => r.load(bytes(JSON.stringify(gltf)), 'tri.gltf'), /tri\.bin|buffer/i);
    r.addResource('tri.bin', new Uint8Array(bin));
    const s = r.load(bytes(JSON.stringify(gltf)), 'tri.gltf');
    assert.equal(s.faces, 1);
    assert.equal(s.vertices, 3);
    r.clearResources();
  });
});

// Same input + options → the wasm build gives the native CLI's counts.
describe('wasm matches the native CLI on real models', { skip: noWasm }, () => {
  const missing = !fs.existsSync(modelsDir)
    ? `models folder ${modelsDir} absent`
    : !cli
      ? 'native anisoquad not built (set ANISOQUAD or build build-web/cli/anisoquad)'
      : false;
  let r;
  before(async () => {
    if (!missing) r = await createRemesher();
  });
  for (const model of realModels) {
    const file = path.join(modelsDir, model);
    test(model, { skip: missing || (!fs.existsSync(file) && `${file} absent`) }, () => {
      const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-node-'));
      const statsFile = path.join(tmp, 'stats.json');
      const t0 = performance.now();
      execFileSync(cli, [file, '--target-vertices', String(target), '--stats', statsFile, '--quiet']);
      const nativeMs = performance.now() - t0;
      const native = JSON.parse(fs.readFileSync(statsFile, 'utf8'));
      fs.rmSync(tmp, { recursive: true, force: true });

      const t1 = performance.now();
      r.load(fs.readFileSync(file), model);
      const wasm = r.remesh({ targetVertices: target });
      const wasmMs = performance.now() - t1;

      // Load, repair and the cross field are deterministic across platforms.
      assert.deepEqual(wasm.input, native.input, 'input statistics (after repair) identical');
      assert.equal(wasm.singularities, native.singularities, 'singularities');
      assert.equal(wasm.mode, native.mode);
      // Later stages round per-edge jumps and search spacings: last-ulp
      // differences between x86-64 (SSE, glibc libm) and wasm (scalar, musl
      // libm) may move a few lines, so counts agree within a tolerance and
      // the result's validity must match exactly.
      for (const key of ['vertices', 'faces', 'quads'])
        near(wasm.output[key], native.output[key], `output.${key}`, 0.05);
      near(wasm.dense.lines, native.dense.lines, 'dense.lines', 0.1);
      for (const key of ['nonmanifold_edges', 'components', 'euler_characteristic'])
        assert.equal(wasm.output[key], native.output[key], `output.${key}`);
      assert.equal(wasm.output.target_reached, native.output.target_reached, 'target reached');
      const exact = ['vertices', 'faces', 'quads', 'triangles', 'other_polygons'].every((k) => wasm.output[k] === native.output[k]);
      const res = r.result();
      assert.equal(res.positions.length, wasm.output.vertices * 3);
      const stages = Object.keys(native.timings_ms)
        .filter((k) => native.timings_ms[k] > 0 || wasm.timings_ms[k] > 0)
        .map((k) => `${k} ${native.timings_ms[k].toFixed(0)}/${wasm.timings_ms[k].toFixed(0)}`);
      console.log(`# ${model}: wasm ${wasm.output.vertices} vertices ${wasm.output.faces} faces, native ${native.output.vertices} / ${native.output.faces}${exact ? ' (identical)' : ''}; ` +
        `native ${nativeMs.toFixed(0)} ms vs wasm ${wasmMs.toFixed(0)} ms (stage native/wasm ms: ${stages.join(', ')})`);
    });
  }
});

// |actual - expected| within `fraction` of expected (at least 2).
function near(actual, expected, what, fraction) {
  const tol = Math.max(2, Math.ceil(Math.abs(expected) * fraction));
  assert.ok(Math.abs(actual - expected) <= tol, `${what}: wasm ${actual} vs native ${expected} (tolerance ${tol})`);
}
