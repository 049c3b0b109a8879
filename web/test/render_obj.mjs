// Developer snapshot of OBJ files without the page: flat-shaded faces, their
// polygon edges, `l` polylines and coloured points, from four directions.
//   node web/test/render_obj.mjs OUT.png FILE.obj [MORE.obj ...]
// Each file: faces (f, polygons) drawn grey with black edges; lines (l) in
// colour; a file whose vertices carry colours ("v x y z r g b") and has no
// faces is drawn as points. Needs web/node_modules (three, playwright-core).
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const root = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '../..');
const [out, ...files] = process.argv.slice(2);
if (!out || files.length === 0) {
  console.error('usage: node web/test/render_obj.mjs OUT.png FILE.obj [MORE.obj ...]');
  process.exit(2);
}
const texts = files.map((f) => fs.readFileSync(f, 'utf8'));
const page = `<!doctype html><html><body style="margin:0;background:#fff">
<script type="importmap">{"imports":{"three":"/three/build/three.module.js"}}</script>
<script type="module">
import * as THREE from 'three';
const texts = await (await fetch('/data.json')).json();
const W = 1600, H = 1200;
const renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
renderer.setSize(W, H); renderer.setClearColor(0xffffff); renderer.setScissorTest(true); document.body.appendChild(renderer.domElement);
const scene = new THREE.Scene();
scene.add(new THREE.HemisphereLight(0xffffff, 0x606060, 2.2));
const box = new THREE.Box3();
const palette = [0xd03030, 0x2060d0, 0x20a040, 0xc08000, 0x8030c0];
texts.forEach((text, i) => {
  const v = [], c = [], faces = [], lines = [];
  for (const raw of text.split('\\n')) {
    const t = raw.trim().split(/\\s+/);
    if (t[0] === 'v') { v.push(t.slice(1, 4).map(Number)); c.push(t.length >= 7 ? t.slice(4, 7).map(Number) : null); }
    else if (t[0] === 'f') faces.push(t.slice(1).map((s) => parseInt(s) - 1));
    else if (t[0] === 'l') lines.push(t.slice(1).map((s) => parseInt(s) - 1));
  }
  const used = new Set([...faces.flat(), ...lines.flat()]);
  v.forEach((p, j) => { if (used.size === 0 || used.has(j)) box.expandByPoint(new THREE.Vector3(...p)); });
  if (faces.length) {
    const pos = [], edge = [], col = [];
    for (const f of faces) {
      const tint = f.length === 4 ? [0.78, 0.78, 0.8] : f.length === 3 ? [0.95, 0.75, 0.45] : [0.6, 0.8, 0.95];
      for (let k = 1; k + 1 < f.length; ++k) for (const j of [f[0], f[k], f[k + 1]]) { pos.push(...v[j]); col.push(...(c[j] || tint)); }
      for (let k = 0; k < f.length; ++k) edge.push(...v[f[k]], ...v[f[(k + 1) % f.length]]);
    }
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.Float32BufferAttribute(pos, 3));
    g.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
    g.computeVertexNormals();
    scene.add(new THREE.Mesh(g, new THREE.MeshLambertMaterial({ vertexColors: true, flatShading: true, side: THREE.DoubleSide, polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1 })));
    const eg = new THREE.BufferGeometry();
    eg.setAttribute('position', new THREE.Float32BufferAttribute(edge, 3));
    scene.add(new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color: 0x202020, transparent: true, opacity: faces.length > 30000 ? 0.15 : 0.6 })));
  }
  if (lines.length) {
    const seg = [];
    for (const l of lines) for (let k = 0; k + 1 < l.length; ++k) seg.push(...v[l[k]], ...v[l[k + 1]]);
    const lg = new THREE.BufferGeometry();
    lg.setAttribute('position', new THREE.Float32BufferAttribute(seg, 3));
    scene.add(new THREE.LineSegments(lg, new THREE.LineBasicMaterial({ color: palette[i % palette.length] })));
  }
  if (!faces.length && !lines.length) {
    const pts = [], col = [];
    v.forEach((p, j) => { pts.push(...p); col.push(...(c[j] || [1, 0, 0])); });
    const pg = new THREE.BufferGeometry();
    pg.setAttribute('position', new THREE.Float32BufferAttribute(pts, 3));
    pg.setAttribute('color', new THREE.Float32BufferAttribute(col, 3));
    scene.add(new THREE.Points(pg, new THREE.PointsMaterial({ size: 9, vertexColors: true, sizeAttenuation: false, depthTest: true })));
  }
});
const center = box.getCenter(new THREE.Vector3()), radius = box.getSize(new THREE.Vector3()).length() / 2;
const dirs = [[1, 0.8, 1.4], [-1.2, -0.6, -1], [0, 1.6, 0.3], [1.5, -0.2, -0.7]];
dirs.forEach((d, i) => {
  const cam = new THREE.PerspectiveCamera(30, (W / 2) / (H / 2), radius * 0.1, radius * 20);
  cam.position.copy(center).add(new THREE.Vector3(...d).normalize().multiplyScalar(radius * 3.6));
  cam.lookAt(center);
  const x = (i % 2) * W / 2, y = (1 - Math.floor(i / 2)) * H / 2;
  renderer.setViewport(x, y, W / 2, H / 2); renderer.setScissor(x, y, W / 2, H / 2);
  renderer.render(scene, cam);
});
window.done = true;
</script></body></html>`;
const server = http.createServer((req, res) => {
  if (req.url === '/') { res.setHeader('content-type', 'text/html'); res.end(page); return; }
  if (req.url === '/data.json') { res.setHeader('content-type', 'application/json'); res.end(JSON.stringify(texts)); return; }
  if (req.url.startsWith('/three/')) {
    const p = path.join(root, 'web/node_modules', req.url);
    if (fs.existsSync(p)) { res.setHeader('content-type', 'text/javascript'); res.end(fs.readFileSync(p)); return; }
  }
  res.statusCode = 404; res.end();
});
await new Promise((r) => server.listen(0, '127.0.0.1', r));
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-render-'));
const ctx = await chromium.launchPersistentContext(userDataDir, {
  executablePath: '/usr/bin/chromium', headless: true, viewport: { width: 1600, height: 1200 },
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
});
const tab = await ctx.newPage();
tab.on('pageerror', (e) => console.error('pageerror', e.message));
await tab.goto(`http://127.0.0.1:${server.address().port}/`);
await tab.waitForFunction(() => window.done === true, null, { timeout: 120000 });
await tab.screenshot({ path: out });
await ctx.close();
server.close();
fs.rmSync(userDataDir, { recursive: true, force: true });
