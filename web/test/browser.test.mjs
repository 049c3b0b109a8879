// End-to-end tests of the page in Debian's Chromium (playwright-core), served
// from web/dist by web/serve.mjs on 127.0.0.1.
//   node --test web/test/browser.test.mjs      (after scripts/build_web.sh)
// Environment: CHROMIUM (default /usr/bin/chromium), AQ_SHARED_MODELS, ANISOQUAD
// (native CLI, default build-web/cli/anisoquad or build/cli/anisoquad),
// AQ_SCREENSHOTS (folder to keep screenshots in).
import { test, describe, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { OBJLoader } from 'three/examples/jsm/loaders/OBJLoader.js';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import bunny from 'bunny';
import { serve } from '../serve.mjs';
import { assertValidGltf } from '../../tests/node/gltf_validator.mjs';
import { chain, glb, gltf, nestedArrays, sharedDag, sphereTriangles, wideAndDeep, withAsset } from '../../tests/node/hostile_gltf.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const web = path.resolve(here, '..');
const repo = path.resolve(web, '..');
const dist = path.join(web, 'dist');
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
const modelsDir = process.env.AQ_SHARED_MODELS || path.resolve(repo, '..', 'shared', 'models');
const cli = [process.env.ANISOQUAD, path.join(repo, 'build-web', 'cli', 'anisoquad'), path.join(repo, 'build', 'cli', 'anisoquad')]
  .filter(Boolean)
  .find((p) => fs.existsSync(p));
const shots = process.env.AQ_SCREENSHOTS || fs.mkdtempSync(path.join(os.tmpdir(), 'aq-shots-'));
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-browser-'));

const skip = !fs.existsSync(path.join(dist, 'index.html'))
  ? 'web/dist missing: run scripts/build_web.sh'
  : !fs.existsSync(executablePath)
    ? `${executablePath} missing: apt-get install chromium`
    : false;

// The same OBJ text the page builds from npm `bunny` (src/main.js).
function bunnyObj() {
  const lines = [];
  for (const p of bunny.positions) lines.push(`v ${p[0]} ${p[1]} ${p[2]}`);
  for (const c of bunny.cells) lines.push(`f ${c[0] + 1} ${c[1] + 1} ${c[2] + 1}`);
  return lines.join('\n') + '\n';
}

// A bumpy torus of 2·nu·nv triangles as OBJ text (a large model made here).
function bumpyTorusObj(nu, nv) {
  const lines = [];
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) {
      const u = (2 * Math.PI * i) / nu;
      const v = (2 * Math.PI * j) / nv;
      const r = 0.35 + 0.03 * Math.sin(7 * u) * Math.cos(5 * v);
      const R = 1 + r * Math.cos(v);
      lines.push(`v ${(R * Math.cos(u)).toFixed(6)} ${(R * Math.sin(u)).toFixed(6)} ${(r * Math.sin(v)).toFixed(6)}`);
    }
  const id = (i, j) => ((i + nu) % nu) * nv + ((j + nv) % nv) + 1;
  for (let i = 0; i < nu; ++i)
    for (let j = 0; j < nv; ++j) {
      lines.push(`f ${id(i, j)} ${id(i + 1, j)} ${id(i + 1, j + 1)}`);
      lines.push(`f ${id(i, j)} ${id(i + 1, j + 1)} ${id(i, j + 1)}`);
    }
  return lines.join('\n') + '\n';
}

// A shipped OBJ as {v: [[x, y, z]...], f: [[a, b, c]...]} (0-based).
function readObj(file) {
  const lines = fs.readFileSync(file, 'utf8').split('\n');
  const v = lines.filter((l) => l.startsWith('v ')).map((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
  const f = lines.filter((l) => l.startsWith('f ')).map((l) => l.trim().split(/\s+/).slice(1, 4).map((t) => parseInt(t, 10) - 1));
  return { v, f };
}

// Binary STL: every triangle with its own three corners, as exporters write it.
function binaryStl({ v, f }) {
  const out = Buffer.alloc(84 + 50 * f.length);
  out.write('solid but binary', 0);  // the size, not the first word, says binary
  out.writeUInt32LE(f.length, 80);
  f.forEach((t, i) => t.forEach((c, k) => v[c].forEach((x, j) => out.writeFloatLE(x, 84 + 50 * i + 12 + 12 * k + 4 * j))));
  return out;
}

// ASCII PLY with an extra vertex property and CRLF line ends.
function asciiPly({ v, f }) {
  const head = ['ply', 'format ascii 1.0', `element vertex ${v.length}`, 'property float x', 'property float y', 'property float z',
    'property uchar red', `element face ${f.length}`, 'property list uchar int vertex_indices', 'end_header'];
  return [...head, ...v.map((p) => `${p.join(' ')} 200`), ...f.map((t) => `3 ${t.join(' ')}`)].join('\r\n') + '\r\n';
}

// A model to drop: a real one when ../shared/models exists, else a shipped one.
function dropModel() {
  const real = path.join(modelsDir, 'spot.obj');
  if (fs.existsSync(real)) return real;
  return path.join(repo, 'models', 'torus.obj');
}

function nativeStats(file, target, extra = []) {
  const out = path.join(tmp, `stats-${path.basename(file)}-${target}${extra.join('')}.json`);
  execFileSync(cli, [file, '--target-vertices', String(target), '--stats', out, '--quiet', ...extra]);
  return JSON.parse(fs.readFileSync(out, 'utf8'));
}

// |actual - expected| within `fraction` of expected (at least 2).
function near(actual, expected, what, fraction = 0.05) {
  const tol = Math.max(2, Math.ceil(Math.abs(expected) * fraction));
  assert.ok(Math.abs(actual - expected) <= tol, `${what}: page ${actual} vs native ${expected} (tolerance ${tol})`);
}

// The page's wasm result against the native CLI on the same file and options.
// Load, repair and the cross field agree exactly; later stages may differ by
// a few lines (last-ulp differences between x86-64 and wasm arithmetic
// change some rounding decisions), so counts agree within 5 % and validity
// exactly (see tests/node/wasm.test.mjs).
function sameOutput(page, native) {
  assert.deepEqual(page.input, native.input, 'input statistics');
  assert.equal(page.singularities, native.singularities, 'singularities');
  for (const k of ['vertices', 'faces', 'quads']) near(page.output[k], native.output[k], `output.${k}`);
  for (const k of ['nonmanifold_edges', 'components', 'euler_characteristic'])
    assert.equal(page.output[k], native.output[k], `output.${k}`);
}

describe('AnisoQuad page in Chromium', { skip, timeout: 600_000 }, () => {
  let server, context, page, url;
  const consoleErrors = [];

  const aq = (fn) => page.evaluate(fn);
  const counts = () => aq(() => ({ results: window.__aq.results, errors: window.__aq.errors }));
  async function waitFor(predicate, arg, timeout = 180_000) {
    await page.waitForFunction(predicate, arg, { timeout, polling: 100 });
  }
  async function waitForResult(before) {
    await waitFor((n) => window.__aq.results > n && window.__aq.status !== 'busy', before.results);
    return aq(() => window.__aq.stats);
  }
  async function waitForError(before) {
    await waitFor((n) => window.__aq.errors > n && window.__aq.status !== 'busy', before.errors);
    return aq(() => window.__aq.lastError);
  }
  // Non-background pixels of the WebGL canvas with only `layers` shown
  // (all current layers when omitted); the user's toggles are restored after.
  async function canvasPixels(layers) {
    return aq(async (only) => {
      const v = window.__aq.viewer;
      const saved = { ...v.visible };
      if (only) for (const name of Object.keys(saved)) v.setVisible(name, only.includes(name));
      const src = v.snapshot();
      if (only) for (const [name, on] of Object.entries(saved)) v.setVisible(name, on);
      const img = new Image();
      img.src = src;
      await img.decode();
      const c = document.createElement('canvas');
      c.width = img.width;
      c.height = img.height;
      const g = c.getContext('2d');
      g.drawImage(img, 0, 0);
      const d = g.getImageData(0, 0, c.width, c.height).data;
      let background = 0;
      for (let i = 0; i < d.length; i += 4)
        if (Math.abs(d[i] - 244) + Math.abs(d[i + 1] - 245) + Math.abs(d[i + 2] - 247) < 6) background++;
      const total = d.length / 4;
      return { total, background, drawn: total - background };
    }, layers || null);
  }
  async function shot(name) {
    const file = path.join(shots, `${name}.png`);
    await page.screenshot({ path: file });
    return file;
  }
  async function setInputFile(file) {
    await page.setInputFiles('#file-input', file);
  }

  before(async () => {
    server = await serve(dist, 0);
    url = `http://127.0.0.1:${server.address().port}/`;
    const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-chromium-'));
    context = await chromium.launchPersistentContext(userDataDir, {
      executablePath,
      headless: true,
      acceptDownloads: true,
      viewport: { width: 1280, height: 800 },
      args: [
        '--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
        '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
      ],
    });
    page = await context.newPage();
    page.on('console', (m) => {
      if (m.type() === 'error') consoleErrors.push(m.text());
    });
    page.on('pageerror', (e) => consoleErrors.push(`uncaught: ${e.message}`));
    const t0 = Date.now();
    await page.goto(url);
    await waitFor(() => window.__aq && window.__aq.results > 0 && window.__aq.status === 'ready');
    console.log(`# default model remeshed ${Date.now() - t0} ms after navigation; screenshots in ${shots}`);
  });

  after(async () => {
    await context?.close();
    server?.close();
    fs.rmSync(tmp, { recursive: true, force: true });
  });

  test('the page opens with the default model remeshed and drawn', async () => {
    const stats = await aq(() => window.__aq.stats);
    assert.equal(await aq(() => window.__aq.model), 'bunny.obj');
    assert.ok(stats.output.vertices > 0 && stats.output.faces > 0);
    await shot('default');
    const all = await canvasPixels();
    const mesh = await canvasPixels(['result']);
    const lines = await canvasPixels(['edges', 'keptLines']);
    assert.ok(mesh.drawn > mesh.total * 0.05, `mesh pixels: ${JSON.stringify(mesh)}`);
    assert.ok(lines.drawn > lines.total * 0.005, `edge/line pixels: ${JSON.stringify(lines)}`);
    assert.ok(all.background > all.total * 0.2, 'the model is framed, not filling the view');
    const withLines = await canvasPixels(['keptLines']);
    if (stats.dense.lines > 0) assert.ok(withLines.drawn > withLines.total * 0.002, 'dense lines drawn');
    // The statistics panel shows the result.
    const shown = await page.textContent('#stats tr[data-stat="output.vertices"] td:last-child');
    assert.match(shown.replace(/,/g, ''), new RegExp(`^${stats.output.vertices}\\b`));
    if (cli) {
      const file = path.join(tmp, 'bunny.obj');
      fs.writeFileSync(file, bunnyObj());
      sameOutput(stats, nativeStats(file, 2000));
    }
  });

  test('layers toggle: lines and field views differ from the quad view', async () => {
    const toggle = async (label) => page.locator('#gui').getByText(label, { exact: true }).click();
    await toggle('quad result');
    await toggle('input mesh');
    await toggle('cross field');
    await toggle('removed lines (dimmed)');
    await page.waitForTimeout(300);
    const visible = await aq(() => ({ ...window.__aq.viewer.visible }));
    assert.deepEqual(
      [visible.result, visible.input, visible.field, visible.removedLines],
      [false, true, true, true],
      'checkboxes drive the layers',
    );
    const px = await canvasPixels();
    await shot('layers-lines-field');
    assert.ok(px.drawn > px.total * 0.05, 'input mesh drawn');
    // restore
    await toggle('quad result');
    await toggle('input mesh');
    await toggle('cross field');
    await toggle('removed lines (dimmed)');
  });

  test('opening a model file gives the native CLI result', async () => {
    const file = dropModel();
    const before = await counts();
    const t0 = Date.now();
    await setInputFile(file);
    const stats = await waitForResult(before);
    const ms = Date.now() - t0;
    const pageMs = await aq(() => window.__aq.timings.dropToResult);
    console.log(`# ${path.basename(file)}: file → result ${ms} ms (page-measured ${pageMs.toFixed(0)} ms), ` +
      `wasm total ${stats.timings_ms.total.toFixed(0)} ms, ${stats.output.vertices} vertices`);
    assert.equal(await aq(() => window.__aq.model), path.basename(file));
    await shot('opened');
    if (cli) sameOutput(stats, nativeStats(file, 2000));
    const px = await canvasPixels(['result']);
    assert.ok(px.drawn > px.total * 0.03);
  });

  test('dropping a file (drop event with a DataTransfer) remeshes it', async () => {
    const text = fs.readFileSync(path.join(repo, 'models', 'ellipsoid.obj'), 'utf8');
    const before = await counts();
    await page.evaluate((t) => {
      const dt = new DataTransfer();
      dt.items.add(new File([t], 'ellipsoid.obj', { type: 'text/plain' }));
      const view = document.getElementById('view');
      for (const type of ['dragenter', 'dragover', 'drop'])
        view.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
    }, text);
    const stats = await waitForResult(before);
    assert.equal(await aq(() => window.__aq.model), 'ellipsoid.obj');
    assert.equal(await page.isVisible('#drop-overlay'), false, 'drop overlay hidden again');
    if (cli) sameOutput(stats, nativeStats(path.join(repo, 'models', 'ellipsoid.obj'), 2000));
  });

  test('a .gltf dropped together with its .bin loads', async () => {
    // The shipped torus as glTF with an external buffer.
    const text = fs.readFileSync(path.join(repo, 'models', 'torus.obj'), 'utf8').split('\n');
    const v = text.filter((l) => l.startsWith('v ')).flatMap((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
    const f = text.filter((l) => l.startsWith('f ')).flatMap((l) => l.trim().split(/\s+/).slice(1, 4).map((t) => parseInt(t, 10) - 1));
    const pos = Buffer.from(new Float32Array(v).buffer);
    const idx = Buffer.from(new Uint32Array(f).buffer);
    const min = [0, 1, 2].map((k) => Math.min(...v.filter((_, i) => i % 3 === k)));
    const max = [0, 1, 2].map((k) => Math.max(...v.filter((_, i) => i % 3 === k)));
    const gltf = {
      asset: { version: '2.0' },
      scenes: [{ nodes: [0] }],
      nodes: [{ mesh: 0 }],
      meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
      buffers: [{ uri: 'torus.bin', byteLength: pos.length + idx.length }],
      bufferViews: [
        { buffer: 0, byteOffset: 0, byteLength: pos.length },
        { buffer: 0, byteOffset: pos.length, byteLength: idx.length },
      ],
      accessors: [
        { bufferView: 0, componentType: 5126, count: v.length / 3, type: 'VEC3', min, max },
        { bufferView: 1, componentType: 5125, count: f.length, type: 'SCALAR' },
      ],
    };
    const dir = fs.mkdtempSync(path.join(tmp, 'gltf-'));
    fs.writeFileSync(path.join(dir, 'torus.gltf'), JSON.stringify(gltf));
    fs.writeFileSync(path.join(dir, 'torus.bin'), Buffer.concat([pos, idx]));
    // Without its .bin: a clear error naming the missing file.
    let before = await counts();
    await setInputFile(path.join(dir, 'torus.gltf'));
    const err = await waitForError(before);
    assert.match(err.message, /torus\.(gltf|bin)/);
    before = await counts();
    await setInputFile([path.join(dir, 'torus.gltf'), path.join(dir, 'torus.bin')]);
    const stats = await waitForResult(before);
    assert.equal(await aq(() => window.__aq.model), 'torus.gltf');
    assert.equal(stats.input.vertices, v.length / 3);
    assert.equal(stats.input.faces, f.length / 3);
    if (cli) sameOutput(stats, nativeStats(path.join(dir, 'torus.gltf'), 2000));
  });

  // Drops bytes as a file named `name` (a DataTransfer, as a real drop).
  async function dropBytes(name, bytes) {
    await page.evaluate(
      ({ name, base64 }) => {
        const raw = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
        const dt = new DataTransfer();
        dt.items.add(new File([raw], name));
        const view = document.getElementById('view');
        for (const type of ['dragenter', 'dragover', 'drop'])
          view.dispatchEvent(new DragEvent(type, { dataTransfer: dt, bubbles: true, cancelable: true }));
      },
      { name, base64: Buffer.from(bytes).toString('base64') },
    );
  }

  test('dropping an STL and a PLY remeshes each, as the native CLI does', async () => {
    const mesh = readObj(path.join(repo, 'models', 'ellipsoid.obj'));
    const files = { 'ellipsoid.stl': binaryStl(mesh), 'ellipsoid.ply': Buffer.from(asciiPly(mesh)) };
    for (const [name, bytes] of Object.entries(files)) {
      const before = await counts();
      await dropBytes(name, bytes);
      const stats = await waitForResult(before);
      assert.equal(await aq(() => window.__aq.model), name);
      assert.equal(stats.input.vertices, mesh.v.length, `${name}: welded to the OBJ's vertices`);
      assert.equal(stats.input.faces, mesh.f.length, name);
      assert.ok(stats.output.quads > 0.8 * stats.output.faces, name);
      await shot(`dropped-${name.replace('.', '-')}`);
      const file = path.join(tmp, name);
      fs.writeFileSync(file, bytes);
      if (cli) sameOutput(stats, nativeStats(file, 2000));
    }
    // A truncated STL: one line naming the file; the PLY's result stays.
    const before = await counts();
    await dropBytes('cut.stl', files['ellipsoid.stl'].subarray(0, 1000));
    const err = await waitForError(before);
    assert.match(err.message, /^cut\.stl: truncated binary STL/);
    assert.equal(await aq(() => window.__aq.model), 'ellipsoid.ply');
    assert.ok(await page.isVisible('#message'));
  });

  test('a result that misses its target says why in a warning that stays', async () => {
    // 1200 separate icosahedra: each needs 4 vertices at least, 4800 in all.
    const t = (1 + Math.sqrt(5)) / 2;
    const corners = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
    const faces = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
    const lines = [];
    for (let i = 0; i < 1200; i++) {
      const at = [i % 12, Math.floor(i / 12) % 10, Math.floor(i / 120)].map((c) => 6 * c);
      for (const p of corners) lines.push(`v ${p[0] + at[0]} ${p[1] + at[1]} ${p[2] + at[2]}`);
      for (const f of faces) lines.push(`f ${f.map((k) => 12 * i + k + 1).join(' ')}`);
    }
    const before = await counts();
    await dropBytes('spheres.obj', Buffer.from(lines.join('\n') + '\n'));
    const stats = await waitForResult(before);
    const o = stats.output;
    assert.equal(o.target_reached, false);
    assert.ok(o.vertices >= 4800, `${o.vertices} vertices`);
    assert.ok(await page.isVisible('#message'));
    assert.equal(await page.getAttribute('#message', 'class'), 'warning');
    const message = await page.textContent('#message');
    assert.ok(message.startsWith(`${o.vertices.toLocaleString('en-US')} vertices for a target of ${o.target_vertices.toLocaleString('en-US')}: `), message);
    assert.match(message, /the fewest found for an input of 1200 part\(s\), 0 boundary loop\(s\) and genus 0/);
    await page.waitForTimeout(4500);
    assert.ok(await page.isVisible('#message'), 'a warning does not go by itself');
    await shot('target-not-reached');
    // The model before it again (the next tests use it): a result within the target clears the warning.
    const mesh = readObj(path.join(repo, 'models', 'ellipsoid.obj'));
    const again = await counts();
    await dropBytes('ellipsoid.ply', Buffer.from(asciiPly(mesh)));
    const back = await waitForResult(again);
    assert.equal(back.output.target_reached, true);
    assert.equal(await page.isVisible('#message'), false, 'the warning is cleared by a result within the target');
  });

  test('the pure quads toggle gives 100 % quads in the statistics, also after a retarget', async () => {
    const toggle = page.locator('#gui').getByText('pure quads (100 %)', { exact: true });
    const model = await aq(() => window.__aq.model);
    let before = await counts();
    await toggle.click();
    let stats = await waitForResult(before);
    assert.equal(await aq(() => window.__aq.params.quadsOnly), true);
    assert.equal(stats.output.quads_only, true);
    assert.equal(stats.output.quads, stats.output.faces, 'every face a quad');
    assert.equal(stats.quality.quad_fraction, 1);
    near(stats.output.vertices, 2000, 'pure-quad vertices');
    const shown = await page.textContent('#stats tr[data-stat="output.quads"] td:last-child');
    assert.match(shown, /\(100\.0 %\)/, `statistics panel: ${shown}`);
    assert.match(await page.textContent('#stats'), /pure quads/);
    const file = await shot('pure-quads');
    console.log(`# pure quads on ${model}: ${stats.output.vertices} vertices, ${stats.output.faces} quads; screenshot ${file}`);
    const px = await canvasPixels(['result']);
    assert.ok(px.drawn > px.total * 0.03, 'the pure-quad mesh is drawn');
    if (cli) sameOutput(stats, nativeStats(path.join(tmp, model), 2000, ['--quads-only']));
    // The slider re-extracts and the result stays pure quads.
    before = await counts();
    const box = page.locator('#gui .lil-controller', { hasText: 'target vertices' }).locator('input');
    await box.fill('1200');
    await box.press('Enter');
    await box.blur();
    await waitForResult(before);
    await waitFor(() => window.__aq.stats.metrics_pending === false && window.__aq.status !== 'busy');
    stats = await aq(() => window.__aq.stats);
    assert.equal(stats.output.target_vertices, 1200);
    assert.equal(stats.output.quads, stats.output.faces, 'pure quads after the retarget');
    near(stats.output.vertices, 1200, 'retargeted pure-quad vertices');
    if (cli) sameOutput(stats, nativeStats(path.join(tmp, model), 1200, ['--quads-only']));
    // Off again, back at 2000 for the next tests.
    before = await counts();
    await box.fill('2000');
    await box.press('Enter');
    await box.blur();
    await waitForResult(before);
    before = await counts();
    await toggle.click();
    stats = await waitForResult(before);
    assert.equal(stats.output.quads_only, false);
    if (cli) sameOutput(stats, nativeStats(path.join(tmp, model), 2000));
  });

  test('a crease angle of 35° keeps the cube’s edges and corners, as the native CLI does', async () => {
    const file = path.join(repo, 'models', 'cube.obj');
    let before = await counts();
    await setInputFile(file);
    let stats = await waitForResult(before);
    assert.equal(stats.input.creases.count, 0, 'creases are off by default');
    assert.equal(stats.quality.creases_kept, undefined);
    const box = page.locator('#gui .lil-controller', { hasText: 'crease angle' }).locator('input');
    await box.fill('35');
    await box.press('Enter');
    await box.blur();
    assert.equal(await aq(() => window.__aq.params.creaseAngle), 35);
    before = await counts();
    await clickRemesh();
    stats = await waitForResult(before);
    assert.equal(stats.input.creases.count, 12, '12 creases');
    assert.equal(stats.input.creases.corners, 8, '8 corners');
    assert.ok(stats.quality.creases_kept >= 0.95, `creases kept ${stats.quality.creases_kept}`);
    assert.match(await page.textContent('#stats tr[data-stat="input.creases"]'), /12 curves, 8 corners/);
    assert.match(await page.textContent('#stats tr[data-stat="quality.creases_kept"]'), /\d+\.\d %/);
    const px = await canvasPixels(['creases']);
    assert.ok(px.drawn > 0, 'the creases layer is drawn');
    const file2 = await shot('creases');
    console.log(`# cube with creases: ${stats.output.vertices} vertices, creases kept ${(100 * stats.quality.creases_kept).toFixed(1)} %, RMS ${stats.error.rms.toExponential(2)}; screenshot ${file2}`);
    if (cli) sameOutput(stats, nativeStats(file, 2000, ['--crease-angle', '35']));
    // Off again for the tests after this one.
    await box.fill('0');
    await box.press('Enter');
    await box.blur();
    before = await counts();
    await clickRemesh();
    stats = await waitForResult(before);
    assert.equal(stats.input.creases.count, 0);
  });

  test('the target-vertices slider retargets the result', async () => {
    const file = dropModel();
    let before = await counts();
    await setInputFile(file);
    const first = await waitForResult(before);
    const target = 800;
    before = await counts();
    const box = page.locator('#gui .lil-controller', { hasText: 'target vertices' }).locator('input');
    await box.fill(String(target));
    await box.press('Enter');
    await box.blur();
    await waitForResult(before);
    await waitFor(() => window.__aq.stats.metrics_pending === false && window.__aq.status !== 'busy');
    const stats = await aq(() => window.__aq.stats);
    assert.equal(stats.output.target_vertices, target);
    await shot('retargeted');
    if (cli) {
      const native = nativeStats(file, target);
      sameOutput(stats, native);
      const nativeFirst = nativeStats(file, 2000);
      if (native.output.vertices !== nativeFirst.output.vertices)
        assert.notEqual(stats.output.vertices, first.output.vertices, 'vertex count changed');
    } else if (!/not available/.test(stats.output.note)) {
      assert.notEqual(stats.output.vertices, first.output.vertices, 'vertex count changed');
    }
    const timing = await aq(() => window.__aq.timings.retarget);
    console.log(`# retarget to ${target}: ${timing.toFixed(0)} ms, ${first.output.vertices} → ${stats.output.vertices} vertices`);
    // Back to the default for the next tests.
    before = await counts();
    await box.fill('2000');
    await box.press('Enter');
    await box.blur();
    await waitForResult(before);
  });

  test('dragging the slider re-extracts without metrics and measures on release', async () => {
    const before = await aq(() => window.__aq.retargets.length);
    const slider = page.locator('#gui .lil-controller', { hasText: 'target vertices' }).locator('.lil-slider');
    const box = await slider.boundingBox();
    const y = box.y + box.height / 2;
    // 2000 of 50…20000 sits near 10 % of the track; drag from there to ~5 % in steps.
    await page.mouse.move(box.x + box.width * 0.1, y);
    await page.mouse.down();
    for (let i = 1; i <= 8; ++i) {
      await page.mouse.move(box.x + box.width * (0.1 - 0.006 * i), y);
      await page.waitForTimeout(120); // longer than the 30 ms drag debounce
    }
    await page.mouse.up();
    await waitFor((n) => {
      const r = window.__aq.retargets;
      return r.length > n && r[r.length - 1].metrics && window.__aq.status !== 'busy';
    }, before);
    const log = (await aq(() => window.__aq.retargets)).slice(before);
    const fast = log.filter((r) => !r.metrics);
    assert.ok(fast.length >= 2, `fast retargets while dragging: ${JSON.stringify(log)}`);
    const last = log[log.length - 1];
    assert.ok(last.metrics, 'the release measures');
    const stats = await aq(() => window.__aq.stats);
    assert.equal(stats.metrics_pending, false);
    assert.ok(stats.error.rms > 0 && stats.error.hausdorff >= stats.error.rms, 'distance measured after release');
    assert.equal(stats.output.target_vertices, last.target);
    assert.equal(await aq(() => window.__aq.params.targetVertices), last.target);
    assert.ok(new Set(log.map((r) => r.target)).size >= 2, 'the target moved');
    const ms = fast.map((r) => r.ms).sort((a, b) => a - b);
    console.log(`# drag: ${fast.length} fast retargets, ${ms[0].toFixed(0)}–${ms[ms.length - 1].toFixed(0)} ms; release (with metrics) ${last.ms.toFixed(0)} ms`);
    // Back to the default for the next tests.
    const b = await counts();
    const input = page.locator('#gui .lil-controller', { hasText: 'target vertices' }).locator('input');
    await input.fill('2000');
    await input.press('Enter');
    await input.blur();
    await waitForResult(b);
    await waitFor(() => window.__aq.stats.metrics_pending === false && window.__aq.status !== 'busy');
  });

  test('export OBJ and GLB produce files that three.js parses', async () => {
    const stats = await aq(() => window.__aq.stats);
    const [objDownload] = await Promise.all([page.waitForEvent('download'), page.click('#export-obj')]);
    const objText = fs.readFileSync(await objDownload.path(), 'utf8');
    assert.match(objDownload.suggestedFilename(), /-quad\.obj$/);
    const lines = objText.split('\n');
    assert.equal(lines.filter((l) => l.startsWith('v ')).length, stats.output.vertices);
    assert.equal(lines.filter((l) => l.startsWith('f ')).length, stats.output.faces);
    const quadsInFile = lines.filter((l) => l.startsWith('f ') && l.trim().split(/\s+/).length === 5).length;
    assert.equal(quadsInFile, stats.output.quads, 'quads kept as quads');
    const obj = new OBJLoader().parse(objText);
    let objVerts = 0;
    obj.traverse((o) => {
      if (o.isMesh) objVerts += o.geometry.attributes.position.count;
    });
    assert.ok(objVerts > 0, 'OBJLoader found geometry');

    const [glbDownload] = await Promise.all([page.waitForEvent('download'), page.click('#export-glb')]);
    const glb = fs.readFileSync(await glbDownload.path());
    assert.equal(glb.subarray(0, 4).toString('latin1'), 'glTF');
    const gltf = await new Promise((resolve, reject) =>
      new GLTFLoader().parse(glb.buffer.slice(glb.byteOffset, glb.byteOffset + glb.byteLength), '', resolve, reject),
    );
    let triangles = 0;
    gltf.scene.traverse((o) => {
      if (o.isMesh) triangles += (o.geometry.index ? o.geometry.index.count : o.geometry.attributes.position.count) / 3;
    });
    const expected = stats.output.triangles + 2 * stats.output.quads;
    assert.ok(triangles >= expected, `GLB has ${triangles} triangles, result needs at least ${expected}`);
    // Valid glTF 2.0 (Khronos validator: 0 errors, 0 warnings), the .glb and
    // the .gltf of the Export folder.
    await assertValidGltf(glb, glbDownload.suggestedFilename());
    await page.locator('#gui .lil-title', { hasText: 'Export' }).click();
    const [gltfDownload] = await Promise.all([
      page.waitForEvent('download'),
      page.locator('#gui .lil-controller', { hasText: 'result glTF' }).locator('button').click(),
    ]);
    assert.match(gltfDownload.suggestedFilename(), /-quad\.gltf$/);
    await assertValidGltf(fs.readFileSync(await gltfDownload.path()), gltfDownload.suggestedFilename());
    await page.locator('#gui .lil-title', { hasText: 'Export' }).click();
  });

  test('deep and wide glTF node trees load in the worker; hostile ones show their message and the page goes on', async () => {
    // The wasm stack is small: a recursive walk of 100 000 levels crashed the worker.
    const file = (name, bytes) => ({ name, mimeType: name.endsWith('.glb') ? 'model/gltf-binary' : 'model/gltf+json', buffer: Buffer.from(bytes) });
    for (const [name, bytes, parts] of [
      ['chain10.gltf', gltf(chain(10)), 1],
      ['chain10000.glb', glb(chain(10_000)), 1],
      ['chain100000.gltf', gltf(chain(100_000)), 1],
      ['forest.glb', glb(wideAndDeep(4, 20_000)), 4],
    ]) {
      const before = await counts();
      await setInputFile(file(name, bytes));
      const stats = await waitForResult(before);
      assert.equal(await aq(() => window.__aq.model), name);
      assert.equal(stats.input.raw_faces, parts * sphereTriangles, name);
      assert.equal(stats.input.components, parts, name);
      assert.ok(stats.output.vertices > 0, name);
    }
    const kept = await aq(() => ({ model: window.__aq.model, vertices: window.__aq.stats.output.vertices }));
    for (const [name, bytes, type, message] of [
      ['v7.gltf', gltf(withAsset({ version: '7.0' })), 'InvalidInputError', /^v7\.gltf: glTF version 7\.0 is not supported/],
      ['min.glb', glb(withAsset({ version: '2.0', minVersion: '2.2' })), 'InvalidInputError', /^min\.glb: requires glTF 2\.2 \(asset\.minVersion\)/],
      ['nested.gltf', gltf(chain(1), { rawTail: `,"extras":${nestedArrays(100_000)}` }), 'InvalidInputError', /^nested\.gltf: JSON nested more than 64 levels deep$/],
      ['dag.gltf', gltf(sharedDag(40, { mesh: false })), 'ResourceLimitError', /^dag\.gltf: the scene expands to more than 2000000 node and primitive instances/],
      ['instanced.gltf', gltf(sharedDag(40)), 'ResourceLimitError', /^instanced\.gltf: \d+ triangles need about \d+ MB, more than the limit of 3072 MB$/],
    ]) {
      const before = await counts();
      await setInputFile(file(name, bytes));
      const err = await waitForError(before);
      assert.equal(err.name, type, name);
      assert.match(err.message, message);
      assert.match(await page.textContent('#message'), message);
      assert.deepEqual(await aq(() => ({ model: window.__aq.model, vertices: window.__aq.stats.output.vertices })), kept);
    }
    await shot('hostile-gltf-error');
    const before = await counts();
    await setInputFile(path.join(repo, 'models', 'sphere.obj'));
    await waitForResult(before);
    assert.equal(await aq(() => window.__aq.model), 'sphere.obj');
  });

  test('a corrupt file shows the error, keeps the previous result, and the next good file works', async () => {
    const previous = await aq(() => ({ model: window.__aq.model, vertices: window.__aq.stats.output.vertices }));
    let before = await counts();
    await setInputFile({ name: 'broken.glb', mimeType: 'model/gltf-binary', buffer: Buffer.from('definitely not a glb file') });
    const err = await waitForError(before);
    assert.equal(err.name, 'InvalidInputError');
    assert.match(err.message, /broken\.glb/);
    assert.ok(await page.isVisible('#message'));
    assert.match(await page.textContent('#message'), /broken\.glb/);
    await shot('error');
    const now = await aq(() => ({ model: window.__aq.model, vertices: window.__aq.stats.output.vertices }));
    assert.deepEqual(now, previous, 'previous result kept');
    const px = await canvasPixels(['result']);
    assert.ok(px.drawn > px.total * 0.03, 'previous result still drawn');

    before = await counts();
    await setInputFile({ name: 'bad.obj', mimeType: 'text/plain', buffer: Buffer.from('v 0 0 0\nf 1 2 3\n') });
    const err2 = await waitForError(before);
    assert.match(err2.message, /bad\.obj/);

    before = await counts();
    await setInputFile(path.join(repo, 'models', 'sphere.obj'));
    await waitForResult(before);
    assert.equal(await aq(() => window.__aq.model), 'sphere.obj');
    assert.equal(await aq(() => window.__aq.lastError), null);
    assert.equal(await page.isVisible('#message'), false, 'the old error is cleared by a good result');
  });

  // What the page shows of its current result, to compare before/after a failing run.
  async function shown() {
    return {
      ...(await aq(() => ({
        model: window.__aq.model,
        stats: window.__aq.stats,
        summary: window.__aq.summary,
        table: document.getElementById('stats').innerHTML,
        waiting: !!window.__aq.viewer.waiting,
      }))),
      pixels: (await canvasPixels(['result'])).drawn,
    };
  }
  function sameShown(now, previous, what) {
    assert.equal(now.model, previous.model, `${what}: model`);
    assert.deepEqual(now.stats, previous.stats, `${what}: statistics`);
    assert.deepEqual(now.summary, previous.summary, `${what}: input summary`);
    assert.equal(now.table, previous.table, `${what}: statistics panel`);
    assert.equal(now.waiting, false, `${what}: the viewer shows a result, not a new input`);
    // Same layers, same camera: the same picture (a little slack for the rasterizer).
    assert.ok(Math.abs(now.pixels - previous.pixels) <= previous.pixels * 0.01 && previous.pixels > 0,
      `${what}: result pixels ${now.pixels} vs ${previous.pixels}`);
  }
  async function clickRemesh() {
    await page.locator('#gui').getByText('Remesh', { exact: true }).click();
  }

  test('cancel from the UI during a long run on a large model: idle at once, result kept, next run works', async () => {
    const previous = await shown();
    const b0 = await counts();
    // A bumpy torus of 300 000 triangles: tens of seconds of wasm work.
    await setInputFile({ name: 'big-torus.obj', mimeType: 'text/plain', buffer: Buffer.from(bumpyTorusObj(300, 500)) });
    // Past the load (the viewer shows the new input) and into the remesh.
    const stages = ['cross_field', 'parameterization', 'tracing', 'elimination', 'extraction', 'metrics'];
    await waitFor((s) => window.__aq.model === 'big-torus.obj' && s.includes(window.__aq.progress?.stage), stages, 120_000);
    const during = await aq(() => ({ status: window.__aq.status, stage: window.__aq.progress.stage, waiting: window.__aq.viewer.waiting }));
    assert.deepEqual([during.status, during.waiting], ['busy', true], 'the large model is being remeshed');
    assert.ok(await page.isVisible('#cancel'), 'a Cancel button is visible during the run');
    await shot('cancel-before');
    const t0 = Date.now();
    await page.click('#cancel');
    await waitFor(() => window.__aq.status !== 'busy', null, 5_000);
    const cancelMs = Date.now() - t0;
    console.log(`# cancelled during ${during.stage}: idle ${cancelMs} ms after the click`);
    assert.ok(cancelMs < 5_000);
    assert.equal(await aq(() => window.__aq.status), 'ready');
    assert.equal(await page.isVisible('#progress'), false, 'progress panel closed');
    assert.equal((await counts()).results, b0.results, 'the cancelled run gave no result');
    assert.equal(await aq(() => window.__aq.lastError?.name), 'CancelledError');
    assert.match(await page.textContent('#message'), /Cancelled/);
    await shot('cancel-after');
    sameShown(await shown(), previous, 'after cancel');
    // The terminated run never comes back later.
    await page.waitForTimeout(1500);
    assert.equal((await counts()).results, b0.results, 'no late result');
    assert.equal(await aq(() => window.__aq.status), 'ready');

    // A new run completes, on the previous model (restored into the fresh worker).
    const b1 = await counts();
    const t1 = Date.now();
    await clickRemesh();
    const again = await waitForResult(b1);
    console.log(`# remesh after cancel: ${Date.now() - t1} ms (fresh worker, model restored)`);
    assert.deepEqual(again.input, previous.stats.input, 'the previous model, not the cancelled one');
    assert.deepEqual(again.output, previous.stats.output, 'the same result as before the cancel');
  });

  test('cancel while the large file is still loading keeps the result too', async () => {
    const previous = await shown();
    const b0 = await counts();
    await setInputFile({ name: 'big-torus.obj', mimeType: 'text/plain', buffer: Buffer.from(bumpyTorusObj(300, 500)) });
    await waitFor(() => window.__aq.status === 'busy', null, 10_000);
    const t0 = Date.now();
    await page.click('#cancel');
    await waitFor(() => window.__aq.status !== 'busy', null, 5_000);
    console.log(`# cancelled at ${await aq(() => window.__aq.progress?.stage)}: idle ${Date.now() - t0} ms after the click`);
    assert.equal((await counts()).results, b0.results);
    sameShown(await shown(), previous, 'after a cancelled load');
    const b1 = await counts();
    await setInputFile(path.join(repo, 'models', 'torus.obj'));
    const stats = await waitForResult(b1);
    assert.equal(await aq(() => window.__aq.model), 'torus.obj');
    assert.ok(stats.output.vertices > 0);
  });

  test('a remesh that fails after its model loaded keeps the previous model and result', async () => {
    const previous = await shown();
    // A target beyond the slider's range trips the memory guard in the remesh,
    // after the new file has loaded and is being shown.
    await aq(() => (window.__aq.params.targetVertices = 1e8));
    const b0 = await counts();
    try {
      await setInputFile(path.join(repo, 'models', 'ellipsoid.obj'));
      const err = await waitForError(b0);
      assert.equal(err.name, 'ResourceLimitError');
      assert.match(err.message, /^ellipsoid\.obj: .*more than the limit/);
      assert.match(await page.textContent('#message'), /ellipsoid\.obj/);
    } finally {
      await aq(() => (window.__aq.params.targetVertices = 2000));
    }
    assert.equal((await counts()).results, b0.results);
    sameShown(await shown(), previous, 'after the failed remesh');
    // The worker is back on the previous model: the next run gives its result.
    const b1 = await counts();
    await clickRemesh();
    const again = await waitForResult(b1);
    assert.deepEqual(again.input, previous.stats.input, 'the previous model');
    assert.deepEqual(again.output, previous.stats.output);
  });

  test('an out-of-memory remesh (std::bad_alloc in wasm) is an error message; the same worker goes on', async () => {
    const previous = await shown();
    const r = await aq(async () => {
      const client = window.__aq.client;
      const worker = (window.__aqWorker = client.worker);
      const t0 = performance.now();
      // Past the memory guard: the 4 GB heap fills up and an allocation fails.
      const error = await client.remesh({ targetVertices: 1e8, maxMemoryMb: 1e9 }).then(() => null, (e) => ({ name: e.name, message: e.message }));
      return { error, ms: performance.now() - t0, sameWorker: client.worker === worker };
    });
    console.log(`# bad_alloc in the worker after ${r.ms.toFixed(0)} ms: ${r.error && r.error.message}`);
    assert.ok(r.error, 'the run failed');
    assert.equal(r.error.name, 'ResourceLimitError', r.error.message);
    assert.match(r.error.message, /: out of memory \(the WebAssembly heap is limited to \d+ MB\)/);
    assert.equal(r.sameWorker, true, 'the worker survived (not restarted)');
    sameShown(await shown(), previous, 'after bad_alloc');
    // The page's next run works in that worker.
    const b1 = await counts();
    await clickRemesh();
    const again = await waitForResult(b1);
    assert.deepEqual(again.input, previous.stats.input);
    assert.deepEqual(again.output, previous.stats.output);
    assert.equal(await aq(() => window.__aq.client.worker === window.__aqWorker), true, 'still the same worker');
    // A wasm heap never shrinks: give the 4 GB back (a fresh worker) for the tests after this one.
    await aq(() => window.__aq.client.cancel());
  });

  test('the <aniso-quad> component demo remeshes, mirrors attributes and exports', async () => {
    const demo = await context.newPage();
    const errors = [];
    demo.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
    demo.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
    await demo.goto(new URL('component.html', url).href);
    await demo.waitForFunction(() => window.__component && window.__component.remeshed >= 2, null, { timeout: 180_000 });
    const info = await demo.evaluate(() => {
      const a = document.getElementById('a');
      return {
        canvas: !!a.shadowRoot.querySelector('canvas'),
        target: a.targetVertices,
        mode: a.mode,
        stats: a.stats.output.target_vertices,
        progress: window.__component.progress,
      };
    });
    assert.deepEqual([info.canvas, info.target, info.mode, info.stats], [true, 1500, 'anisotropic', 1500]);
    assert.ok(info.progress > 0, 'progress events');
    await demo.screenshot({ path: path.join(shots, 'component.png') });
    // Property → attribute → retarget.
    const retargeted = await demo.evaluate(
      () =>
        new Promise((resolve) => {
          const a = document.getElementById('a');
          a.addEventListener('remeshed', (e) => resolve({ attr: a.getAttribute('target-vertices'), target: e.detail.output.target_vertices }), { once: true });
          a.targetVertices = 900;
        }),
    );
    assert.deepEqual(retargeted, { attr: '900', target: 900 });
    const exported = await demo.evaluate(async () => (await (await document.getElementById('a').export('obj')).text()).split('\n').filter((l) => l.startsWith('v ')).length);
    assert.equal(exported, await demo.evaluate(() => document.getElementById('a').stats.output.vertices));
    // The component's glTF exports are valid glTF 2.0 (Khronos validator).
    for (const format of ['glb', 'gltf']) {
      const base64 = await demo.evaluate(async (f) => {
        const bytes = new Uint8Array(await (await document.getElementById('a').export(f)).arrayBuffer());
        let text = '';
        for (let i = 0; i < bytes.length; i += 0x8000) text += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
        return btoa(text);
      }, format);
      await assertValidGltf(Buffer.from(base64, 'base64'), `component.${format}`);
    }
    // A bad buffer raises an 'error' event and a rejected promise; the result stays.
    const bad = await demo.evaluate(async () => {
      const a = document.getElementById('a');
      const before = a.stats.output.vertices;
      const seen = new Promise((resolve) => a.addEventListener('error', (e) => resolve(e.detail), { once: true }));
      let rejected = null;
      await a.load(new Uint8Array([1, 2, 3]), 'junk.glb').catch((e) => (rejected = e.name));
      return { detail: await seen, rejected, kept: a.stats.output.vertices === before };
    });
    assert.equal(bad.detail.name, 'InvalidInputError');
    assert.match(bad.detail.message, /junk\.glb/);
    assert.equal(bad.rejected, 'InvalidInputError');
    assert.ok(bad.kept);
    assert.deepEqual(errors, []);
    await demo.close();
  });

  test('the component works when imported by a page of another origin', async () => {
    const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-embed-'));
    fs.writeFileSync(
      path.join(dir, 'index.html'),
      `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,"><body style="margin:0">
      <p style="font:20px serif">A foreign page</p>
      <aniso-quad id="q" style="width:600px;height:400px" src="${new URL('models/torus.obj', url).href}" target-vertices="1000"></aniso-quad>
      <script type="module">
        window.__embed = { remeshed: 0, error: null };
        const q = document.getElementById('q');
        q.addEventListener('remeshed', () => window.__embed.remeshed++);
        q.addEventListener('error', (e) => (window.__embed.error = e.detail.message));
        import('${new URL('aniso-quad.js', url).href}');
      </script>`,
    );
    const other = await serve(dir, 0);
    const embed = await context.newPage();
    const errors = [];
    embed.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
    embed.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
    try {
      await embed.goto(`http://127.0.0.1:${other.address().port}/`);
      await embed.waitForFunction(() => window.__embed && (window.__embed.remeshed > 0 || window.__embed.error), null, { timeout: 120_000 });
      assert.equal(await embed.evaluate(() => window.__embed.error), null);
      // The host page's styles are untouched, the component's are scoped.
      assert.equal(await embed.evaluate(() => document.styleSheets.length), 0);
      await embed.screenshot({ path: path.join(shots, 'embedded.png') });
      assert.deepEqual(errors, []);
    } finally {
      await embed.close();
      other.close();
      fs.rmSync(dir, { recursive: true, force: true });
    }
  });

  test('no uncaught errors on the console', () => {
    assert.deepEqual(consoleErrors, []);
  });
});
