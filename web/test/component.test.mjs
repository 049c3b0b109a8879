// Browser tests of the <aniso-quad> web component (issue 7) in Debian's
// Chromium (playwright-core):
//  * the npm package (web/package, scripts/build_package.sh) installs from its
//    `npm pack` tarball into an empty folder, and a page served from there
//    uses it (worker and wasm found relative to the module);
//  * the demo page with two elements (web/dist/component.html): both remesh,
//    each with its own worker and statistics; attributes ↔ properties;
//    target-vertices only retargets; cancel(); removing an element terminates
//    its worker; no console errors.
//   node --test web/test/component.test.mjs   (after scripts/build_web.sh and scripts/build_package.sh)
// Environment: CHROMIUM (default /usr/bin/chromium).
import { test, describe, before, after } from 'node:test';
import assert from 'node:assert/strict';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { serve } from '../serve.mjs';

const here = path.dirname(fileURLToPath(import.meta.url));
const web = path.resolve(here, '..');
const repo = path.resolve(web, '..');
const dist = path.join(web, 'dist');
const pkgDir = path.join(web, 'package');
const executablePath = process.env.CHROMIUM || '/usr/bin/chromium';
const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-component-'));

const noBrowser = !fs.existsSync(executablePath) ? `${executablePath} missing: apt-get install chromium` : false;
const skipPackage =
  noBrowser || (!fs.existsSync(path.join(pkgDir, 'dist', 'aniso-quad.js')) ? 'web/package/dist missing: run scripts/build_package.sh' : false);
const skipDemo = noBrowser || (!fs.existsSync(path.join(dist, 'component.html')) ? 'web/dist missing: run scripts/build_web.sh' : false);

// Counts workers per page: every Worker records the request types it is sent
// and whether it was terminated (the element's worker is el._client.worker).
function instrumentWorkers() {
  const Native = window.Worker;
  window.__workers = [];
  window.Worker = class extends Native {
    constructor(...args) {
      super(...args);
      this.__rec = { id: window.__workers.length, sent: [], terminated: false };
      window.__workers.push(this.__rec);
    }
    postMessage(message, transfer) {
      this.__rec.sent.push(message && message.type);
      return super.postMessage(message, transfer);
    }
    terminate() {
      this.__rec.terminated = true;
      return super.terminate();
    }
  };
}

let browser;
async function launch() {
  if (browser) return browser;
  const userDataDir = fs.mkdtempSync(path.join(tmp, 'chromium-'));
  browser = await chromium.launchPersistentContext(userDataDir, {
    executablePath,
    headless: true,
    viewport: { width: 1200, height: 800 },
    args: [
      '--headless', '--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
      '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run',
    ],
  });
  return browser;
}

async function newPage(errors) {
  const page = await (await launch()).newPage();
  await page.addInitScript(instrumentWorkers);
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(`uncaught: ${e.message}`));
  return page;
}

after(async () => {
  await browser?.close();
  fs.rmSync(tmp, { recursive: true, force: true });
});

describe('the aniso-quad npm package', { skip: skipPackage, timeout: 300_000 }, () => {
  let tarball, app, installed;

  before(() => {
    const packDir = path.join(tmp, 'pack');
    fs.mkdirSync(packDir);
    const out = execFileSync('npm', ['pack', '--silent', '--pack-destination', packDir], { cwd: pkgDir, encoding: 'utf8' });
    tarball = path.join(packDir, out.trim().split('\n').pop());
    app = path.join(tmp, 'app');
    fs.mkdirSync(app);
    execFileSync('npm', ['install', tarball, '--offline', '--no-audit', '--no-fund', '--loglevel=error'], { cwd: app, stdio: 'pipe' });
    installed = path.join(app, 'node_modules', 'aniso-quad');
  });

  test('npm pack gives a tarball with the module, worker, wasm and types, and no dependencies', () => {
    assert.ok(fs.statSync(tarball).size > 100_000, 'tarball holds the wasm');
    const meta = JSON.parse(fs.readFileSync(path.join(installed, 'package.json'), 'utf8'));
    assert.equal(meta.name, 'aniso-quad');
    assert.equal(meta.type, 'module');
    assert.equal(meta.dependencies, undefined, 'no runtime dependencies (three.js is bundled)');
    assert.equal(meta.types, './aniso-quad.d.ts');
    for (const f of ['dist/aniso-quad.js', 'dist/worker.js', 'dist/aniso_quad.wasm', 'aniso-quad.d.ts', 'README.md'])
      assert.ok(fs.existsSync(path.join(installed, f)), `${f} installed`);
    // The exports resolve (node resolves them even though the element needs a DOM).
    const resolve = (spec) =>
      execFileSync(process.execPath, ['--input-type=module', '-e', `console.log(import.meta.resolve(${JSON.stringify(spec)}))`], {
        cwd: app,
        encoding: 'utf8',
      }).trim();
    assert.ok(resolve('aniso-quad').endsWith('/node_modules/aniso-quad/dist/aniso-quad.js'));
    assert.ok(resolve('aniso-quad/worker.js').endsWith('/dist/worker.js'));
    assert.ok(resolve('aniso-quad/aniso_quad.wasm').endsWith('/dist/aniso_quad.wasm'));
    // No bare imports left for the browser to fail on.
    const code = fs.readFileSync(path.join(installed, 'dist', 'aniso-quad.js'), 'utf8');
    assert.doesNotMatch(code, /\bfrom\s*["'](?![./])/, 'bare import specifier in the bundle');
    // The declarations name the API.
    const dts = fs.readFileSync(path.join(installed, 'aniso-quad.d.ts'), 'utf8');
    for (const s of ['class AnisoQuadElement', 'targetVertices', 'load(', 'remesh(', 'export(', 'cancel(', "'aniso-quad': AnisoQuadElement", 'HTMLElementTagNameMap'])
      assert.ok(dts.includes(s), `d.ts mentions ${s}`);
  });

  test('a page served from the install folder (not the package folder) uses the element', async () => {
    const site = path.join(app, 'site');
    fs.mkdirSync(path.join(site, 'models'), { recursive: true });
    fs.copyFileSync(path.join(repo, 'models', 'torus.obj'), path.join(site, 'models', 'torus.obj'));
    fs.writeFileSync(
      path.join(site, 'index.html'),
      `<!doctype html><meta charset="utf-8"><link rel="icon" href="data:,">
      <script type="importmap">{"imports": {"aniso-quad": "/node_modules/aniso-quad/dist/aniso-quad.js"}}</script>
      <h1>consumer page</h1>
      <aniso-quad id="q" style="width:500px;height:360px" src="models/torus.obj" target-vertices="900"></aniso-quad>
      <script type="module">
        window.__embed = { remeshed: 0, bubbled: 0, error: null, stats: null };
        document.addEventListener('remeshed', () => window.__embed.bubbled++);
        const q = document.getElementById('q');
        q.addEventListener('remeshed', (e) => { window.__embed.remeshed++; window.__embed.stats = e.detail; });
        q.addEventListener('error', (e) => (window.__embed.error = e.detail.message));
        await import('aniso-quad');
        window.__embed.defined = customElements.get('aniso-quad') === q.constructor;
      </script>`,
    );
    // Serve the install folder: the page lives in /site/, the package in /node_modules/.
    const server = await serve(app, 0);
    const errors = [];
    const page = await newPage(errors);
    const requests = [];
    page.on('request', (r) => requests.push(new URL(r.url()).pathname));
    try {
      await page.goto(`http://127.0.0.1:${server.address().port}/site/`);
      await page.waitForFunction(() => window.__embed && (window.__embed.remeshed > 0 || window.__embed.error), null, {
        timeout: 120_000,
        polling: 100,
      });
      const r = await page.evaluate(() => window.__embed);
      assert.equal(r.error, null);
      assert.equal(r.defined, true);
      assert.equal(r.remeshed, 1);
      assert.equal(r.bubbled, 1, 'remeshed bubbles out of the element');
      assert.equal(r.stats.output.target_vertices, 900);
      assert.ok(r.stats.output.vertices > 0 && r.stats.output.quads > 0);
      for (const f of ['aniso-quad.js', 'worker.js', 'aniso_quad.wasm'])
        assert.ok(requests.includes(`/node_modules/aniso-quad/dist/${f}`), `${f} loaded from the package: ${requests.join(' ')}`);
      assert.ok(await page.evaluate(() => !!document.getElementById('q').shadowRoot.querySelector('canvas')));
      assert.equal(await page.evaluate(() => document.styleSheets.length), 0, 'no global CSS');
      assert.deepEqual(errors, []);
    } finally {
      await page.close();
      server.close();
    }
  });
});

describe('the <aniso-quad> demo page with two elements', { skip: skipDemo, timeout: 600_000 }, () => {
  let server, page;
  const errors = [];
  const waitFor = (fn, arg, timeout = 180_000) => page.waitForFunction(fn, arg, { timeout, polling: 100 });

  before(async () => {
    server = await serve(dist, 0);
    page = await newPage(errors);
    await page.goto(`http://127.0.0.1:${server.address().port}/component.html`);
    await waitFor(() => window.__component && window.__component.last.a && window.__component.last.b);
  });

  after(async () => {
    await page?.close();
    server?.close();
  });

  test('both elements remesh, each with its own worker and statistics', async () => {
    const r = await page.evaluate(() => {
      const [a, b] = ['a', 'b'].map((id) => document.getElementById(id));
      return {
        last: window.__component.last,
        stats: [a.stats, b.stats],
        workers: [a._client.worker.__rec, b._client.worker.__rec],
        count: window.__workers.length,
        canvases: [a, b].map((el) => el.shadowRoot.querySelectorAll('canvas').length),
      };
    });
    const [a, b] = r.stats;
    assert.deepEqual(r.last.a, a, 'a event detail is a.stats');
    assert.deepEqual(r.last.b, b, 'b event detail is b.stats');
    assert.equal(a.output.target_vertices, 1500);
    assert.equal(b.output.target_vertices, 800);
    assert.notEqual(a.input.vertices, b.input.vertices, 'torus and ellipsoid differ');
    const torus = fs.readFileSync(path.join(repo, 'models', 'torus.obj'), 'utf8').split('\n').filter((l) => l.startsWith('v ')).length;
    const ellipsoid = fs.readFileSync(path.join(repo, 'models', 'ellipsoid.obj'), 'utf8').split('\n').filter((l) => l.startsWith('v ')).length;
    assert.equal(a.input.vertices, torus);
    assert.equal(b.input.vertices, ellipsoid);
    for (const s of [a, b]) {
      assert.ok(s.output.quads > 0);
      assert.equal(s.output.nonmanifold_edges, 0);
    }
    assert.equal(r.count, 2, 'one worker per element');
    assert.notEqual(r.workers[0].id, r.workers[1].id);
    for (const w of r.workers) assert.deepEqual(w.sent, ['load', 'remesh']);
    assert.deepEqual(r.canvases, [1, 1]);
  });

  test('attributes are mirrored as properties (kebab-case ↔ camelCase)', async () => {
    const r = await page.evaluate(() => {
      const el = document.createElement('aniso-quad'); // never connected: no worker
      const defaults = { targetVertices: el.targetVertices, spacing: el.spacing, mode: el.mode, alphaN: el.alphaN, alphaV: el.alphaV, src: el.src, quadsOnly: el.quadsOnly, creaseAngle: el.creaseAngle };
      // quads-only is a boolean attribute: present (any value but "false") = on.
      const flags = [];
      for (const value of ['', 'quads-only', 'true', 'false']) {
        el.setAttribute('quads-only', value);
        flags.push(el.quadsOnly);
      }
      el.quadsOnly = true;
      flags.push(el.getAttribute('quads-only'));
      el.quadsOnly = false;
      flags.push(el.hasAttribute('quads-only'));
      el.setAttribute('target-vertices', '1234');
      el.setAttribute('alpha-n', '0.5');
      el.setAttribute('alpha-v', '0.25');
      el.setAttribute('spacing', '0.01');
      el.setAttribute('mode', 'uniform');
      el.setAttribute('crease-angle', '35');
      el.setAttribute('src', 'models/sphere.obj');
      el.setAttribute('layers', 'result,edges');
      el.setAttribute('show', 'lines,quads');
      const fromAttrs = { targetVertices: el.targetVertices, alphaN: el.alphaN, alphaV: el.alphaV, spacing: el.spacing, mode: el.mode, creaseAngle: el.creaseAngle, src: el.src, layers: el.layers, show: el.show };
      el.targetVertices = 777;
      el.alphaN = 0.9;
      el.alphaV = 0.1;
      el.spacing = 0.02;
      el.mode = 'anisotropic';
      el.creaseAngle = 20;
      el.src = 'models/torus.obj';
      el.layers = 'input';
      el.show = 'field';
      const attrs = {};
      for (const a of el.getAttributeNames()) attrs[a] = el.getAttribute(a);
      el.setAttribute('target-vertices', 'garbage');
      const garbage = el.targetVertices;
      return { defaults, flags, fromAttrs, attrs, garbage, observed: el.constructor.observedAttributes, workers: window.__workers.length };
    });
    assert.deepEqual(r.defaults, { targetVertices: 2000, spacing: 0, mode: 'anisotropic', alphaN: 0.5, alphaV: 0.5, src: '', quadsOnly: false, creaseAngle: 0 });
    assert.deepEqual(r.flags, [true, true, true, false, '', false]);
    assert.deepEqual(r.fromAttrs, { targetVertices: 1234, alphaN: 0.5, alphaV: 0.25, spacing: 0.01, mode: 'uniform', creaseAngle: 35, src: 'models/sphere.obj', layers: 'result,edges', show: 'lines,quads' });
    assert.deepEqual(r.attrs, {
      'target-vertices': '777', 'alpha-n': '0.9', 'alpha-v': '0.1', spacing: '0.02', mode: 'anisotropic', 'crease-angle': '20', src: 'models/torus.obj', layers: 'input', show: 'field',
    });
    assert.equal(r.garbage, 2000, 'an unparsable number falls back to the default');
    for (const a of ['src', 'target-vertices', 'spacing', 'mode', 'alpha-n', 'alpha-v', 'quads-only', 'crease-angle', 'layers', 'show']) assert.ok(r.observed.includes(a), a);
    assert.equal(r.workers, 2, 'a disconnected element starts no worker');
  });

  test('target-vertices re-runs only the retarget; spacing/mode remesh without reloading', async () => {
    const change = (attr, value) =>
      page.evaluate(
        ([attr, value]) =>
          new Promise((resolve, reject) => {
            const a = document.getElementById('a');
            const rec = a._client.worker.__rec;
            const from = rec.sent.length;
            a.addEventListener('remeshed', (e) => resolve({ sent: rec.sent.slice(from), stats: e.detail }), { once: true });
            a.addEventListener('error', (e) => reject(new Error(e.detail.message)), { once: true });
            a.setAttribute(attr, value);
          }),
        [attr, value],
      );
    const inputBefore = await page.evaluate(() => document.getElementById('a').stats.input);
    let r = await change('target-vertices', '900');
    assert.deepEqual(r.sent, ['retarget']);
    assert.equal(r.stats.output.target_vertices, 900);
    r = await page.evaluate(
      () =>
        new Promise((resolve) => {
          const a = document.getElementById('a');
          const rec = a._client.worker.__rec;
          const from = rec.sent.length;
          a.addEventListener('remeshed', (e) => resolve({ sent: rec.sent.slice(from), stats: e.detail, attr: a.getAttribute('target-vertices') }), { once: true });
          a.targetVertices = 1100; // the property, through the attribute
        }),
    );
    assert.deepEqual([r.sent, r.attr, r.stats.output.target_vertices], [['retarget'], '1100', 1100]);
    r = await change('mode', 'uniform');
    assert.deepEqual(r.sent, ['remesh']);
    assert.equal(r.stats.mode, 'uniform');
    r = await change('mode', 'anisotropic');
    assert.deepEqual(r.sent, ['remesh']);
    assert.equal(r.stats.mode, 'anisotropic');
    assert.deepEqual(r.stats.input, inputBefore, 'same model, not reloaded');
    // quads-only remeshes; the budget counts the split mesh; a retarget stays pure quads.
    r = await change('quads-only', '');
    assert.deepEqual(r.sent, ['remesh']);
    assert.equal(r.stats.output.quads_only, true);
    assert.equal(r.stats.output.quads, r.stats.output.faces, 'every face a quad');
    assert.ok(Math.abs(r.stats.output.vertices - 1100) <= 55, `${r.stats.output.vertices} vertices`);
    r = await change('target-vertices', '1400');
    assert.deepEqual(r.sent, ['retarget']);
    assert.equal(r.stats.output.quads, r.stats.output.faces);
    r = await page.evaluate(
      () =>
        new Promise((resolve) => {
          const a = document.getElementById('a');
          a.addEventListener('remeshed', (e) => resolve({ stats: e.detail, attr: a.hasAttribute('quads-only') }), { once: true });
          a.quadsOnly = false;
        }),
    );
    assert.deepEqual([r.attr, r.stats.output.quads_only], [false, false]);
    // src may be an STL: a blob URL has no extension, the content says binary STL.
    const ellipsoidObj = fs.readFileSync(path.join(repo, 'models', 'ellipsoid.obj'), 'utf8').split('\n');
    const v = ellipsoidObj.filter((l) => l.startsWith('v ')).map((l) => l.trim().split(/\s+/).slice(1, 4).map(Number));
    const f = ellipsoidObj.filter((l) => l.startsWith('f ')).map((l) => l.trim().split(/\s+/).slice(1, 4).map((t) => parseInt(t, 10) - 1));
    const stl = Buffer.alloc(84 + 50 * f.length);
    stl.writeUInt32LE(f.length, 80);
    f.forEach((t, i) => t.forEach((c, k) => v[c].forEach((x, j) => stl.writeFloatLE(x, 84 + 50 * i + 12 + 12 * k + 4 * j))));
    const blobUrl = await page.evaluate((b64) => URL.createObjectURL(new Blob([Uint8Array.from(atob(b64), (c) => c.charCodeAt(0))])), stl.toString('base64'));
    r = await change('src', blobUrl);
    assert.deepEqual(r.sent, ['load', 'remesh']);
    assert.equal(r.stats.input.vertices, v.length, 'the STL welded to the OBJ vertices');
    r = await change('src', 'models/sphere.obj');
    assert.deepEqual(r.sent, ['load', 'remesh']);
    assert.notDeepEqual(r.stats.input, inputBefore);
    const other = await page.evaluate(() => document.getElementById('b').stats.output.target_vertices);
    assert.equal(other, 800, 'the other element is untouched');
  });

  test('cancel() rejects the running request, keeps the result, and the element works after', async () => {
    const r = await page.evaluate(async () => {
      const a = document.getElementById('a');
      const before = a.stats;
      const oldRec = a._client.worker.__rec;
      const running = a.remesh().then(() => 'finished', (e) => e.name);
      await new Promise((resolve) => setTimeout(resolve, 20));
      a.cancel();
      const outcome = await running;
      const kept = a.stats === before || a.stats.output.vertices === before.output.vertices;
      const next = await a.remesh();
      return { outcome, kept, oldTerminated: oldRec.terminated, newWorker: a._client.worker.__rec.id !== oldRec.id, next: next.output.vertices };
    });
    assert.ok(r.outcome === 'CancelledError' || r.outcome === 'finished', r.outcome);
    assert.ok(r.kept);
    assert.equal(r.oldTerminated, true, 'cancel terminates the worker');
    assert.equal(r.newWorker, true, 'and starts a fresh one');
    assert.ok(r.next > 0, 'the fresh worker remeshes (model restored)');
  });

  test('cancel() while a new large model is remeshed goes back to the previous model and result', async () => {
    const r = await page.evaluate(async () => {
      const a = document.getElementById('a');
      const before = { stats: a.stats, summary: a._summary };
      // A bumpy torus of 160 000 triangles: seconds of remeshing after its load.
      const nu = 200, nv = 400;
      const lines = [];
      for (let i = 0; i < nu; ++i)
        for (let j = 0; j < nv; ++j) {
          const u = (2 * Math.PI * i) / nu, v = (2 * Math.PI * j) / nv;
          const rr = 0.35 + 0.03 * Math.sin(7 * u) * Math.cos(5 * v), R = 1 + rr * Math.cos(v);
          lines.push(`v ${R * Math.cos(u)} ${R * Math.sin(u)} ${rr * Math.sin(v)}`);
        }
      const id = (i, j) => (i % nu) * nv + (j % nv) + 1;
      for (let i = 0; i < nu; ++i)
        for (let j = 0; j < nv; ++j) lines.push(`f ${id(i, j)} ${id(i + 1, j)} ${id(i + 1, j + 1)}`, `f ${id(i, j)} ${id(i + 1, j + 1)} ${id(i, j + 1)}`);
      const remeshing = new Promise((resolve) =>
        a.addEventListener('progress', function on(e) {
          if (['cross_field', 'parameterization', 'tracing'].includes(e.detail.stage)) {
            a.removeEventListener('progress', on);
            resolve(e.detail.stage);
          }
        }),
      );
      const running = a.load(new TextEncoder().encode(lines.join('\n')), 'big-torus.obj').then(() => 'finished', (e) => e.name);
      const stage = await remeshing;
      const during = { waiting: a.viewer.waiting, summary: a._summary.name };
      a.cancel();
      const outcome = await running;
      const after = { stats: a.stats === before.stats, summary: a._summary === before.summary, waiting: a.viewer.waiting };
      const next = await a.remesh();
      return { stage, during, outcome, after, sameInput: JSON.stringify(next.input) === JSON.stringify(before.stats.input) };
    });
    assert.deepEqual(r.during, { waiting: true, summary: 'big-torus.obj' }, `cancelled during ${r.stage}, with the new model shown`);
    assert.equal(r.outcome, 'CancelledError');
    assert.deepEqual(r.after, { stats: true, summary: true, waiting: false }, 'previous statistics, model and view');
    assert.equal(r.sameInput, true, 'the next remesh runs on the previous model');
  });

  test('removing an element terminates its worker and frees its viewer; no console errors', async () => {
    const r = await page.evaluate(async () => {
      const b = document.getElementById('b');
      const rec = b._client.worker.__rec;
      const live = () => window.__workers.filter((w) => !w.terminated).length;
      const before = live();
      let lost = 0;
      b.shadowRoot.querySelector('canvas').addEventListener('webglcontextlost', () => lost++);
      b.remove();
      await new Promise((resolve) => setTimeout(resolve, 100));
      return { terminated: rec.terminated, before, after: live(), viewer: b.viewer, canvases: b.shadowRoot.querySelectorAll('canvas').length, lost };
    });
    assert.equal(r.terminated, true, "the removed element's worker is terminated");
    assert.equal(r.after, r.before - 1);
    assert.equal(r.viewer, null);
    assert.equal(r.canvases, 0);
    assert.equal(r.lost, 1, 'the WebGL context is released');
    // Moving an element (remove + insert in one task) keeps its worker.
    const moved = await page.evaluate(async () => {
      const a = document.getElementById('a');
      const rec = a._client.worker.__rec;
      document.body.append(a);
      await new Promise((resolve) => setTimeout(resolve, 100));
      return { terminated: rec.terminated, same: a._client.worker.__rec === rec };
    });
    assert.deepEqual(moved, { terminated: false, same: true });
    // The remaining element still works, and a new one starts its own worker.
    const still = await page.evaluate(
      () =>
        new Promise((resolve) => {
          const c = document.createElement('aniso-quad');
          c.id = 'c';
          c.setAttribute('target-vertices', '600');
          c.addEventListener('remeshed', (e) => resolve({ target: e.detail.output.target_vertices, workers: window.__workers.length }), { once: true });
          c.src = 'models/ellipsoid.obj';
          document.body.append(c);
        }),
    );
    assert.equal(still.target, 600);
    await page.evaluate(() => document.getElementById('c').remove());
    await page.waitForTimeout(100);
    const live = await page.evaluate(() => window.__workers.filter((w) => !w.terminated).length);
    assert.equal(live, 1, 'only the element still in the page has a worker');
    assert.deepEqual(errors, []);
  });
});
