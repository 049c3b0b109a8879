// three.js view of a remeshing run: the input mesh, the cross field and its
// singularities, the dense curvature lines (coloured by family, removed ones
// dimmed) and the quad-dominant result with crisp polygon edges and
// non-quads highlighted. Shared by the page and the web component.
import * as THREE from 'three';
import { OrbitControls } from 'three/examples/jsm/controls/OrbitControls.js';

export const LAYERS = ['input', 'field', 'singularities', 'creases', 'keptLines', 'removedLines', 'result', 'edges'];

const COLORS = {
  background: 0xf4f5f7,
  input: 0xb9bec7,
  quad: 0xe9edf2,
  triangle: 0xffc94d,
  other: 0xf59f9f,
  // Faces from a local repair (a cell's own triangles stitched to its corners).
  repairedQuad: 0xd0bfff,
  repairedOther: 0xa38cf0,
  edge: 0x1d2430,
  family: [0xd9480f, 0x1971c2],
  removed: 0x9aa3ad,
  field: 0x2b8a3e,
  field2: 0x8ce99a,
  crease: 0xf03e3e,
  positive: 0xe03131,
  negative: 0x364fc7,
};

export class Viewer {
  constructor(container) {
    this.container = container;
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio || 1, 2));
    this.renderer.setClearColor(COLORS.background, 1);
    container.appendChild(this.renderer.domElement);
    this.renderer.domElement.style.display = 'block';
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';

    this.scene = new THREE.Scene();
    this.camera = new THREE.PerspectiveCamera(35, 1, 0.01, 1000);
    this.camera.position.set(0, 0, 3);
    this.controls = new OrbitControls(this.camera, this.renderer.domElement);
    this.controls.enableDamping = true;
    this.controls.addEventListener('change', () => this.requestRender());

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8d8d8d, 1.6));
    this.light = new THREE.DirectionalLight(0xffffff, 1.8);
    this.camera.add(this.light);
    this.light.position.set(1, 2, 3);
    this.scene.add(this.camera);

    this.root = new THREE.Group();
    this.scene.add(this.root);
    this.layers = {};
    for (const name of LAYERS) {
      const g = new THREE.Group();
      g.name = name;
      this.layers[name] = g;
      this.root.add(g);
    }
    this.visible = { input: false, field: false, singularities: true, creases: true, keptLines: true, removedLines: false, result: true, edges: true };
    this.applyVisibility();

    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
    this.animate = this.animate.bind(this);
    this.frame = requestAnimationFrame(this.animate);
  }

  dispose() {
    cancelAnimationFrame(this.frame);
    this.resizeObserver.disconnect();
    for (const name of LAYERS) this.clearLayer(name);
    this.dropPreviousInput();
    this.controls.dispose();
    this.renderer.dispose();
    // Give the WebGL context back now (browsers cap live contexts), not at GC.
    this.renderer.forceContextLoss();
    this.renderer.domElement.remove();
  }

  resize() {
    const w = Math.max(1, this.container.clientWidth);
    const h = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(w, h, false);
    this.camera.aspect = w / h;
    this.camera.updateProjectionMatrix();
    this.requestRender();
  }

  requestRender() {
    this.dirty = true;
  }

  animate() {
    this.frame = requestAnimationFrame(this.animate);
    const moved = this.controls.update();
    if (this.dirty || moved) {
      this.dirty = false;
      this.renderer.render(this.scene, this.camera);
    }
  }

  setVisible(name, on) {
    this.visible[name] = on;
    this.applyVisibility();
  }

  applyVisibility() {
    for (const name of LAYERS) this.layers[name].visible = !!this.visible[name];
    // While a new model waits for its result, show it as the input mesh.
    if (this.waiting) {
      this.layers.input.visible = true;
      for (const name of ['result', 'edges', 'keptLines', 'removedLines', 'field', 'singularities', 'creases']) this.layers[name].visible = false;
    }
    this.requestRender();
  }

  clearLayer(name) {
    const g = this.layers[name];
    for (const child of [...g.children]) {
      g.remove(child);
      child.geometry?.dispose();
      child.material?.dispose();
    }
  }

  /** A newly loaded model: shows its input mesh, framed, until setResult()
   * keeps it or abandonModel() goes back to the model shown before. */
  beginModel(input) {
    if (!this.waiting) {
      // Keep the shown input (the other layers stay as they are) for abandonModel().
      const c = this.camera;
      this.previousInput = {
        children: [...this.layers.input.children],
        sphere: this.sphere,
        origin: this.origin,
        view: { position: c.position.clone(), target: this.controls.target.clone(), near: c.near, far: c.far },
      };
      for (const child of this.previousInput.children) this.layers.input.remove(child);
    }
    this.waiting = true;
    this.setInput(input, true);
    this.applyVisibility();
  }

  /** The new model of beginModel() failed or was cancelled: show the previous
   * model and its result again, framed as before. */
  abandonModel() {
    if (!this.waiting) return;
    this.waiting = false;
    const prev = this.previousInput;
    this.previousInput = null;
    this.clearLayer('input');
    if (prev) {
      for (const child of prev.children) this.layers.input.add(child);
      this.sphere = prev.sphere;
      this.origin = prev.origin;
      // The camera where the user left it.
      this.camera.position.copy(prev.view.position);
      this.camera.near = prev.view.near;
      this.camera.far = prev.view.far;
      this.camera.updateProjectionMatrix();
      this.controls.target.copy(prev.view.target);
      this.controls.update();
    }
    this.applyVisibility();
  }

  // Frees the input kept by beginModel() once a result replaces it.
  dropPreviousInput() {
    if (!this.previousInput) return;
    for (const child of this.previousInput.children) {
      child.geometry?.dispose();
      child.material?.dispose();
    }
    this.previousInput = null;
  }

  // Every layer is drawn relative to the input's centre: the buffers come in
  // double precision, and a part 10⁻³ wide 1000 units from the origin would
  // be quantized by 6 % in the GPU's floats.
  static centre(positions) {
    const lo = [Infinity, Infinity, Infinity];
    const hi = [-Infinity, -Infinity, -Infinity];
    for (let i = 0; i + 2 < positions.length; i += 3)
      for (let k = 0; k < 3; ++k) {
        lo[k] = Math.min(lo[k], positions[i + k]);
        hi[k] = Math.max(hi[k], positions[i + k]);
      }
    return positions.length >= 3 ? lo.map((l, k) => (l + hi[k]) / 2) : [0, 0, 0];
  }

  // Float32 positions relative to the input's centre.
  local(positions) {
    const o = this.origin || [0, 0, 0];
    const out = new Float32Array(positions.length);
    for (let i = 0; i + 2 < positions.length; i += 3)
      for (let k = 0; k < 3; ++k) out[i + k] = positions[i + k] - o[k];
    return out;
  }

  /** The repaired input {positions, triangles}: also frames the camera on it. */
  setInput(input, frame = true) {
    this.clearLayer('input');
    this.origin = Viewer.centre(input.positions);
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(this.local(input.positions), 3));
    geometry.setIndex(new THREE.BufferAttribute(new Uint32Array(input.triangles), 1));
    geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    const material = new THREE.MeshStandardMaterial({
      color: COLORS.input, roughness: 0.8, metalness: 0, side: THREE.DoubleSide,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    });
    this.layers.input.add(new THREE.Mesh(geometry, material));
    this.sphere = geometry.boundingSphere.clone();
    if (frame) this.frame_();
    this.requestRender();
  }

  frame_() {
    const s = this.sphere;
    if (!s) return;
    const r = Math.max(s.radius, 1e-9);
    const dist = r / Math.sin(THREE.MathUtils.degToRad(this.camera.fov / 2)) * 1.05;
    const dir = new THREE.Vector3(0.35, 0.25, 1).normalize();
    this.camera.near = r / 100;
    this.camera.far = dist + r * 10;
    this.camera.position.copy(s.center).addScaledVector(dir, dist);
    this.camera.updateProjectionMatrix();
    this.controls.target.copy(s.center);
    this.controls.update();
    this.requestRender();
  }

  /** Buffers of a remesh/retarget result (see worker.js). */
  setResult(buffers) {
    this.waiting = false;
    this.dropPreviousInput();
    this.applyVisibility();
    if (buffers.result) this.setPolygonResult(buffers.result);
    if (buffers.lines) this.setLines(buffers.lines);
    if (buffers.field) this.setField(buffers.field);
    if (buffers.singularities) this.setSingularities(buffers.singularities);
    if (buffers.creases) this.setCreases(buffers.creases);
    this.requestRender();
  }

  setPolygonResult(res) {
    this.clearLayer('result');
    this.clearLayer('edges');
    const tri = res.triangles;
    const pos = this.local(res.positions);
    const n = tri.length;
    // Non-indexed so each face carries its own colour (quad / triangle /
    // other; repaired faces in their own two shades).
    const p = new Float32Array(n * 3);
    const c = new Float32Array(n * 3);
    const colors = { 4: new THREE.Color(COLORS.quad), 3: new THREE.Color(COLORS.triangle), other: new THREE.Color(COLORS.other) };
    const repairedQuad = new THREE.Color(COLORS.repairedQuad);
    const repairedOther = new THREE.Color(COLORS.repairedOther);
    for (let t = 0; t < n / 3; ++t) {
      const size = res.triangleFaceSizes[t];
      const repaired = res.triangleRepaired && res.triangleRepaired[t];
      const col = repaired ? (size === 4 ? repairedQuad : repairedOther) : colors[size] || colors.other;
      for (let k = 0; k < 3; ++k) {
        const v = tri[3 * t + k];
        const o = 9 * t + 3 * k;
        p[o] = pos[3 * v];
        p[o + 1] = pos[3 * v + 1];
        p[o + 2] = pos[3 * v + 2];
        c[o] = col.r;
        c[o + 1] = col.g;
        c[o + 2] = col.b;
      }
    }
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.BufferAttribute(p, 3));
    geometry.setAttribute('color', new THREE.BufferAttribute(c, 3));
    geometry.computeVertexNormals();
    const material = new THREE.MeshStandardMaterial({
      vertexColors: true, roughness: 0.75, metalness: 0, side: THREE.DoubleSide, flatShading: true,
      polygonOffset: true, polygonOffsetFactor: 1, polygonOffsetUnits: 1,
    });
    this.layers.result.add(new THREE.Mesh(geometry, material));

    const eg = new THREE.BufferGeometry();
    eg.setAttribute('position', new THREE.BufferAttribute(pos, 3));
    eg.setIndex(new THREE.BufferAttribute(new Uint32Array(res.edges), 1));
    this.layers.edges.add(new THREE.LineSegments(eg, new THREE.LineBasicMaterial({ color: COLORS.edge })));
    this.stats = { resultTriangles: n / 3 };
  }

  // Polylines {positions, offsets} → LineSegments index pairs.
  static segments(lines, select) {
    const idx = [];
    const count = lines.offsets.length - 1;
    for (let l = 0; l < count; ++l) {
      if (select && !select(l)) continue;
      for (let i = lines.offsets[l]; i + 1 < lines.offsets[l + 1]; ++i) idx.push(i, i + 1);
    }
    return idx;
  }

  setLines(lines) {
    this.clearLayer('keptLines');
    this.clearLayer('removedLines');
    const count = lines.offsets.length - 1;
    if (count <= 0) return;
    const pos = new THREE.BufferAttribute(this.local(lines.positions), 3);
    // Per-point colour by family.
    const colors = new Float32Array(lines.positions.length);
    const fam = COLORS.family.map((h) => new THREE.Color(h));
    for (let l = 0; l < count; ++l) {
      const col = fam[lines.family[l] ? 1 : 0];
      for (let i = lines.offsets[l]; i < lines.offsets[l + 1]; ++i) colors.set([col.r, col.g, col.b], 3 * i);
    }
    const kept = new THREE.BufferGeometry();
    kept.setAttribute('position', pos);
    kept.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    kept.setIndex(Viewer.segments(lines, (l) => lines.kept[l]));
    this.layers.keptLines.add(new THREE.LineSegments(kept, new THREE.LineBasicMaterial({ vertexColors: true })));
    const removed = new THREE.BufferGeometry();
    removed.setAttribute('position', pos);
    removed.setIndex(Viewer.segments(lines, (l) => !lines.kept[l]));
    this.layers.removedLines.add(
      new THREE.LineSegments(removed, new THREE.LineBasicMaterial({ color: COLORS.removed, transparent: true, opacity: 0.35, depthWrite: false })),
    );
  }

  setField(field) {
    this.clearLayer('field');
    if (field.offsets.length <= 1) return;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(this.local(field.positions), 3));
    const colors = new Float32Array(field.positions.length);
    const fam = [new THREE.Color(COLORS.field), new THREE.Color(COLORS.field2)];
    const count = field.offsets.length - 1;
    for (let l = 0; l < count; ++l) {
      const col = fam[field.family[l] ? 1 : 0];
      for (let i = field.offsets[l]; i < field.offsets[l + 1]; ++i) colors.set([col.r, col.g, col.b], 3 * i);
    }
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    g.setIndex(Viewer.segments(field));
    this.layers.field.add(new THREE.LineSegments(g, new THREE.LineBasicMaterial({ vertexColors: true })));
  }

  // The detected crease curves, drawn over the result.
  setCreases(creases) {
    this.clearLayer('creases');
    if (creases.offsets.length <= 1) return;
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(this.local(creases.positions), 3));
    g.setIndex(Viewer.segments(creases));
    const lines = new THREE.LineSegments(g, new THREE.LineBasicMaterial({ color: COLORS.crease, depthTest: true }));
    lines.renderOrder = 5;
    this.layers.creases.add(lines);
  }

  setSingularities(sing) {
    this.clearLayer('singularities');
    const n = sing.positions.length / 3;
    if (!n) return;
    const colors = new Float32Array(n * 3);
    const pos = new THREE.Color(COLORS.positive);
    const neg = new THREE.Color(COLORS.negative);
    for (let i = 0; i < n; ++i) colors.set(sing.indices[i] >= 0 ? [pos.r, pos.g, pos.b] : [neg.r, neg.g, neg.b], 3 * i);
    const g = new THREE.BufferGeometry();
    g.setAttribute('position', new THREE.BufferAttribute(this.local(sing.positions), 3));
    g.setAttribute('color', new THREE.BufferAttribute(colors, 3));
    // Drawn over the surface (no depth test), so thousands of them (an
    // assembly of many parts) would hide it: the dots shrink past 200.
    const size = Math.max(4, Math.min(10, 10 * Math.sqrt(200 / n)));
    const m = new THREE.PointsMaterial({
      size, sizeAttenuation: false, vertexColors: true, depthTest: false, map: Viewer.dot(), alphaTest: 0.5, transparent: true,
    });
    const points = new THREE.Points(g, m);
    points.renderOrder = 10;
    this.layers.singularities.add(points);
  }

  // A round sprite for points (squares by default).
  static dot() {
    if (!Viewer.dotTexture) {
      const c = document.createElement('canvas');
      c.width = c.height = 64;
      const g = c.getContext('2d');
      g.fillStyle = '#fff';
      g.beginPath();
      g.arc(32, 32, 28, 0, Math.PI * 2);
      g.fill();
      g.strokeStyle = '#000';
      g.lineWidth = 5;
      g.stroke();
      Viewer.dotTexture = new THREE.CanvasTexture(c);
    }
    return Viewer.dotTexture;
  }

  /** PNG data URL of the current view. */
  snapshot() {
    this.renderer.render(this.scene, this.camera);
    return this.renderer.domElement.toDataURL('image/png');
  }
}
