// <aniso-quad> — the embeddable AnisoQuad web component (DESIGN.md §2).
//
//   <script type="module" src="https://host/aniso-quad.js"></script>
//   <aniso-quad src="model.glb" target-vertices="2000"></aniso-quad>
//
// Attributes (mirrored as properties): src, target-vertices (targetVertices),
// spacing, mode (anisotropic|uniform), alpha-n (alphaN), alpha-v (alphaV),
// quads-only (quadsOnly, boolean: pure quads, 100 %), crease-angle (creaseAngle,
// degrees: sharp creases kept as lines; 0 = off),
// layers (comma list of: input, field, singularities, creases, keptLines,
// removedLines, result, edges), show (DESIGN.md's short form: a comma list
// of lines, removed, quads, field, singularities, creases, input; `layers`
// wins when both are set).
// Events (CustomEvents that bubble and are composed): progress (detail
// {stage, fraction}), remeshed (detail = statistics), error (detail {name, message}).
// Methods: load(file | Blob | ArrayBuffer | typed array | URL string, name?),
// remesh(), export(format = 'obj' | 'glb' | 'gltf') → Blob, cancel().
// Removing the element terminates its worker and frees its WebGL context.
// Everything lives in a shadow root: no global CSS, no globals but the tag.
import { Viewer, LAYERS } from './viewer.js';
import { RemeshClient } from './client.js';
import workerUrl from './worker.js?worker&url';

// The `show` attribute's short names and the viewer layers they stand for.
const SHOW_LAYERS = {
  lines: ['keptLines'],
  removed: ['removedLines'],
  quads: ['result', 'edges'],
  field: ['field'],
  singularities: ['singularities'],
  input: ['input'],
  creases: ['creases'],
};

const STYLE = `
:host { display: block; position: relative; width: 100%; height: 420px; overflow: hidden;
  font: 13px/1.4 system-ui, -apple-system, "Segoe UI", Roboto, sans-serif; color: #1d2430;
  background: #f4f5f7; contain: content; }
:host([hidden]) { display: none; }
.view { position: absolute; inset: 0; }
.status { position: absolute; left: 8px; bottom: 8px; right: 8px; display: flex; gap: 8px; align-items: center;
  pointer-events: none; }
.status[hidden], .message[hidden] { display: none; }
.bar { flex: 1; max-width: 240px; height: 6px; border-radius: 3px; background: #0001; overflow: hidden; }
.bar span { display: block; height: 100%; width: 0; background: #1971c2; }
.label { background: #fffd; padding: 1px 6px; border-radius: 4px; }
.message { position: absolute; left: 8px; top: 8px; right: 8px; padding: 6px 10px; border-radius: 5px;
  background: #fff4f4; color: #a51111; border: 1px solid #f1aeae; white-space: pre-wrap; }
`;

const ATTRS = {
  'target-vertices': { prop: 'targetVertices', type: 'int', def: 2000 },
  spacing: { prop: 'spacing', type: 'float', def: 0 },
  mode: { prop: 'mode', type: 'string', def: 'anisotropic' },
  'alpha-n': { prop: 'alphaN', type: 'float', def: 0.5 },
  'alpha-v': { prop: 'alphaV', type: 'float', def: 0.5 },
  'quads-only': { prop: 'quadsOnly', type: 'bool', def: false },
  'crease-angle': { prop: 'creaseAngle', type: 'float', def: 0 },
};

function makeWorker() {
  const url = new URL(workerUrl, import.meta.url);
  // A page on another origin cannot start a worker from our URL directly: a
  // same-origin blob module that imports it can (the server must allow CORS).
  if (typeof location !== 'undefined' && url.origin !== location.origin) {
    const shim = URL.createObjectURL(new Blob([`import ${JSON.stringify(url.href)};`], { type: 'text/javascript' }));
    return new Worker(shim, { type: 'module' });
  }
  return new Worker(url, { type: 'module' });
}

export class AnisoQuadElement extends HTMLElement {
  static get observedAttributes() {
    return ['src', 'layers', 'show', ...Object.keys(ATTRS)];
  }

  constructor() {
    super();
    const root = this.attachShadow({ mode: 'open' });
    root.innerHTML = `<style>${STYLE}</style><div class="view" part="view"></div>
      <div class="status" hidden><span class="bar"><span></span></span><span class="label"></span></div>
      <div class="message" role="alert" hidden></div>`;
    this._view = root.querySelector('.view');
    this._status = root.querySelector('.status');
    this._message = root.querySelector('.message');
    this._stats = null;
    this._summary = null;
    this._loadedSrc = null;
    this._queue = Promise.resolve();
  }

  connectedCallback() {
    if (!this._viewer) {
      this._viewer = new Viewer(this._view);
      this._applyLayers();
    }
    if (!this._client) {
      this._client = new RemeshClient(makeWorker);
      this._client.addEventListener('progress', (e) => this._onProgress(e.detail));
    }
    const src = this.getAttribute('src');
    if (src && src !== this._loadedSrc) this.load(src).catch(() => {});
  }

  disconnectedCallback() {
    // Keep the state for a re-attach in the same task (moves); free it otherwise.
    queueMicrotask(() => {
      if (this.isConnected) return;
      this._client?.dispose();
      this._client = null;
      this._viewer?.dispose();
      this._viewer = null;
      this._loadedSrc = null;
    });
  }

  attributeChangedCallback(name, oldValue, value) {
    if (oldValue === value || !this.isConnected || !this._client) return;
    if (name === 'src') {
      if (value && value !== this._loadedSrc) this.load(value).catch(() => {});
    } else if (name === 'layers' || name === 'show') {
      this._applyLayers();
    } else if (name === 'target-vertices') {
      if (this._summary) this._schedule(() => this._retarget());
    } else if (this._summary) {
      this._schedule(() => this._remesh());
    }
  }

  // ---- properties mirrored on attributes ----
  get src() {
    return this.getAttribute('src') || '';
  }
  set src(v) {
    this.setAttribute('src', v);
  }
  get layers() {
    return this.getAttribute('layers') || '';
  }
  set layers(v) {
    this.setAttribute('layers', v);
  }
  get show() {
    return this.getAttribute('show') || '';
  }
  set show(v) {
    this.setAttribute('show', v);
  }
  /** The last statistics (null before the first result). */
  get stats() {
    return this._stats;
  }
  /** The viewer (three.js scene, camera...) for advanced use. */
  get viewer() {
    return this._viewer;
  }

  /** Loads a model and remeshes it. Resolves with the statistics. */
  load(input, name) {
    if (input instanceof URL) input = input.href;
    return this._schedule(async () => {
      const { bytes, fileName } = await this._bytesOf(input, name);
      if (typeof input === 'string') this._loadedSrc = input;
      this._showStatus('load', 0);
      const loaded = await this._client.load(fileName, bytes);
      const previous = { summary: this._summary, src: this._loadedSrc };
      this._summary = loaded.stats;
      this._viewer.beginModel(loaded.buffers.input);
      try {
        return await this._remesh();
      } catch (e) {
        // A failed or cancelled remesh of the new model: back to the previous
        // model and result, as the client is (see client.js).
        if (this._stats) {
          this._summary = previous.summary;
          this._loadedSrc = previous.src;
          this._viewer?.abandonModel();
        }
        throw e;
      }
    });
  }

  /** Re-runs the pipeline with the current attributes. */
  remesh() {
    return this._schedule(() => this._remesh());
  }

  /** The result as a Blob: 'obj' (polygons, quads kept), 'glb' or 'gltf'. */
  async export(format = 'obj') {
    if (!this._stats) throw Object.assign(new Error('nothing to export yet'), { name: 'InvalidInputError' });
    const bytes = await this._client.exportFile(format);
    const type = format === 'glb' ? 'model/gltf-binary' : format === 'gltf' ? 'model/gltf+json' : 'text/plain';
    return new Blob([bytes], { type });
  }

  /** Stops a running remesh (the previous result stays). */
  cancel() {
    this._client?.cancel();
    this._status.hidden = true;
  }

  // ---- internals ----
  _options() {
    const o = {};
    for (const [attr, { prop }] of Object.entries(ATTRS)) o[prop] = this[prop];
    return o;
  }

  _schedule(task) {
    // One request at a time, in call order; a failure does not block the next.
    const run = this._queue.then(task, task);
    this._queue = run.catch(() => {});
    return run.catch((e) => {
      this._fail(e);
      throw e;
    });
  }

  async _remesh() {
    const msg = await this._client.remesh(this._options());
    return this._show(msg);
  }

  async _retarget() {
    const msg = await this._client.retarget(this.targetVertices);
    return this._show(msg);
  }

  _show(msg) {
    this._viewer.setResult(msg.buffers);
    this._stats = msg.stats;
    this._status.hidden = true;
    this._message.hidden = true;
    this.dispatchEvent(new CustomEvent('remeshed', { detail: msg.stats, bubbles: true, composed: true }));
    return msg.stats;
  }

  _fail(e) {
    this._status.hidden = true;
    this._message.textContent = e.message || String(e);
    this._message.hidden = false;
    this.dispatchEvent(new CustomEvent('error', { detail: { name: e.name || 'Error', message: e.message || String(e) }, bubbles: true, composed: true }));
  }

  _onProgress({ stage, fraction }) {
    this._showStatus(stage, fraction);
    this.dispatchEvent(new CustomEvent('progress', { detail: { stage, fraction }, bubbles: true, composed: true }));
  }

  _showStatus(stage, fraction) {
    this._status.hidden = false;
    this._status.querySelector('.bar span').style.width = `${Math.round(fraction * 100)}%`;
    this._status.querySelector('.label').textContent = `${stage.replace('_', ' ')} ${Math.round(fraction * 100)}%`;
  }

  _applyLayers() {
    if (!this._viewer) return;
    let list = this.layers.split(',').map((s) => s.trim()).filter(Boolean);
    if (!list.length) list = this.show.split(',').flatMap((s) => SHOW_LAYERS[s.trim()] || []);
    if (!list.length) return;
    for (const name of LAYERS) this._viewer.setVisible(name, list.includes(name));
  }

  async _bytesOf(input, name) {
    if (typeof input === 'string') {
      const url = new URL(input, document.baseURI);
      const res = await fetch(url);
      if (!res.ok) throw Object.assign(new Error(`${input}: HTTP ${res.status}`), { name: 'IOError' });
      return { bytes: await res.arrayBuffer(), fileName: name || decodeURIComponent(url.pathname.split('/').pop() || 'model') };
    }
    if (typeof Blob !== 'undefined' && input instanceof Blob)
      return { bytes: await input.arrayBuffer(), fileName: name || input.name || 'model' };
    if (input instanceof ArrayBuffer) return { bytes: input, fileName: name || 'model' };
    if (ArrayBuffer.isView(input))
      return { bytes: input.buffer.slice(input.byteOffset, input.byteOffset + input.byteLength), fileName: name || 'model' };
    throw Object.assign(new TypeError('load() expects a File, Blob, ArrayBuffer, typed array or URL'), { name: 'InvalidInputError' });
  }
}

for (const [attr, { prop, type, def }] of Object.entries(ATTRS)) {
  Object.defineProperty(AnisoQuadElement.prototype, prop, {
    get() {
      const v = this.getAttribute(attr);
      // A boolean attribute is on when present (quads-only, quads-only=""), off when absent or "false".
      if (type === 'bool') return v !== null && v !== 'false';
      if (v === null || v === '') return def;
      if (type === 'int') {
        const n = Math.round(Number(v));
        return Number.isFinite(n) ? n : def;
      }
      if (type === 'float') {
        const n = Number(v);
        return Number.isFinite(n) ? n : def;
      }
      return v;
    },
    set(v) {
      if (type === 'bool') {
        if (v && v !== 'false') this.setAttribute(attr, '');
        else this.removeAttribute(attr);
      } else this.setAttribute(attr, String(v));
    },
  });
}

if (!customElements.get('aniso-quad')) customElements.define('aniso-quad', AnisoQuadElement);
