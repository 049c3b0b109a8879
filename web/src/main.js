// The AnisoQuad page: drag-and-drop / file button → worker (wasm) → three.js
// view, parameters, per-stage progress, statistics and export. It opens with
// the Stanford bunny (npm `bunny`) already remeshed.
import GUI from 'lil-gui';
import bunny from 'bunny';
import { Viewer } from './viewer.js';
import { RemeshClient } from './client.js';

const STAGES = ['load', 'clean', 'working_mesh', 'curvature', 'cross_field', 'parameterization', 'tracing', 'elimination', 'extraction', 'metrics'];
const $ = (id) => document.getElementById(id);

// State visible to the browser tests (window.__aq).
const state = {
  status: 'starting', // starting | busy | ready | error
  model: null,
  summary: null,
  stats: null,
  lastError: null,
  results: 0,
  errors: 0,
  cancels: 0,
  progress: null, // the last {stage, fraction}
  timings: {},
  retargets: [], // {target, vertices, metrics, ms} per finished retarget (the tests read it)
};
window.__aq = state;

const viewer = new Viewer($('view'));
const client = new RemeshClient(() => new Worker(new URL('./worker.js', import.meta.url), { type: 'module' }));
state.viewer = viewer;
state.client = client;

const params = {
  targetVertices: 2000,
  spacing: 0,
  alphaN: 0.5,
  alphaV: 0.5,
  mode: 'anisotropic',
  quadsOnly: false,
  creaseAngle: 0,
  remesh: () => runRemesh(),
};
state.params = params;

// ---- parameters panel ----
const gui = new GUI({ container: $('gui'), title: 'Parameters' });
const targetCtl = gui.add(params, 'targetVertices', 50, 20000, 10).name('target vertices');
// Retarget while dragging (latest value wins; re-extraction only, a few ms)
// and once more on release with the distance metrics.
let dragTimer = 0;
targetCtl.onChange(() => {
  clearTimeout(dragTimer);
  dragTimer = setTimeout(() => retarget({ metrics: false }), 30);
});
targetCtl.onFinishChange(() => {
  clearTimeout(dragTimer);
  retarget();
});
gui.add(params, 'spacing', 0, 0.1, 0.001).name('spacing (0 = auto)');
gui.add(params, 'alphaN', 0, 1, 0.05).name('αn (normal)');
gui.add(params, 'alphaV', 0, 1, 0.05).name('αv (volume)');
gui.add(params, 'mode', ['anisotropic', 'uniform']);
// Pure quads: every face split in four through its centre; the target counts the split mesh.
gui.add(params, 'quadsOnly').name('pure quads (100 %)').onChange(() => runRemesh());
// Sharp creases (degrees; 0 = off, 35 suits CAD parts): lines along them, never removed.
gui.add(params, 'creaseAngle', 0, 90, 1).name('crease angle (0 = off)');
gui.add(params, 'remesh').name('Remesh');
const exportGui = gui.addFolder('Export');
const exports = {
  obj: () => download('obj', 'obj', 'text/plain'),
  glb: () => download('glb', 'glb', 'model/gltf-binary'),
  gltf: () => download('gltf', 'gltf', 'model/gltf+json'),
  lines: () => download('lines', 'obj', 'text/plain', '-lines'),
  field: () => download('field', 'obj', 'text/plain', '-field'),
};
exportGui.add(exports, 'obj').name('result OBJ (polygons)');
exportGui.add(exports, 'glb').name('result GLB');
exportGui.add(exports, 'gltf').name('result glTF');
exportGui.add(exports, 'lines').name('dense lines OBJ');
exportGui.add(exports, 'field').name('cross field OBJ');
exportGui.close();
const layerGui = gui.addFolder('Layers');
const layerNames = {
  input: 'input mesh',
  field: 'cross field',
  singularities: 'singularities',
  creases: 'creases',
  keptLines: 'kept lines',
  removedLines: 'removed lines (dimmed)',
  result: 'quad result',
  edges: 'quad edges',
};
for (const [key, label] of Object.entries(layerNames))
  layerGui.add(viewer.visible, key).name(label).onChange((v) => viewer.setVisible(key, v)).listen();

// ---- messages ----
function showMessage(text, kind = 'error') {
  const el = $('message');
  el.textContent = text;
  el.className = kind;
  el.hidden = false;
  clearTimeout(showMessage.timer);
  // Errors and warnings stay until clicked or replaced; notes go by themselves.
  if (kind === 'info') showMessage.timer = setTimeout(() => (el.hidden = true), 4000);
}
$('message').addEventListener('click', () => ($('message').hidden = true));

function fail(err) {
  state.lastError = { name: err.name, message: err.message };
  state.errors++;
  if (err.name === 'CancelledError') showMessage('Cancelled. The previous result is kept.', 'info');
  else showMessage(err.message || String(err));
}

// ---- progress ----
function resetProgress(title, stages) {
  $('progress-title').textContent = title;
  const list = $('stages');
  list.innerHTML = '';
  for (const s of stages) {
    const li = document.createElement('li');
    li.dataset.stage = s;
    li.innerHTML = `<span>${s.replace('_', ' ')}</span><span class="bar"><span></span></span><span class="pct"></span>`;
    list.appendChild(li);
  }
  $('progress').hidden = false;
}
function setProgress(stage, fraction) {
  let li = $('stages').querySelector(`li[data-stage="${stage}"]`);
  if (!li) {
    resetProgress.extra = true;
    li = document.createElement('li');
    li.dataset.stage = stage;
    li.innerHTML = `<span>${stage.replace('_', ' ')}</span><span class="bar"><span></span></span><span class="pct"></span>`;
    $('stages').appendChild(li);
  }
  // Earlier stages are done once a later one reports.
  for (const prev of $('stages').children) {
    if (prev === li) break;
    prev.classList.add('done');
    prev.querySelector('.bar span').style.width = '100%';
    prev.querySelector('.pct').textContent = '100%';
  }
  li.querySelector('.bar span').style.width = `${Math.round(fraction * 100)}%`;
  li.querySelector('.pct').textContent = `${Math.round(fraction * 100)}%`;
  if (fraction >= 1) li.classList.add('done');
}
client.addEventListener('progress', (e) => {
  state.progress = { stage: e.detail.stage, fraction: e.detail.fraction };
  setProgress(e.detail.stage, e.detail.fraction);
});
client.addEventListener('error', (e) => fail(e.detail));

let busyCount = 0;
function setBusy(on) {
  busyCount = Math.max(0, busyCount + (on ? 1 : -1));
  const busy = busyCount > 0;
  state.status = busy ? 'busy' : state.stats ? 'ready' : 'error';
  $('progress').hidden = !busy;
  for (const id of ['export-obj', 'export-glb']) $(id).disabled = busy || !state.stats;
}
// Cancel terminates the worker: every request in flight rejects with
// CancelledError at once, and each run's own error path puts the previous
// result back (see openModel) and ends its busy state. A retarget asked for
// meanwhile (slider) is dropped too.
$('cancel').addEventListener('click', () => {
  state.cancels++;
  clearTimeout(dragTimer);
  retargetWanted = null;
  client.cancel();
});

// ---- statistics ----
const fmt = (v, digits = 0) =>
  typeof v === 'number' ? (digits ? v.toFixed(digits) : Math.round(v).toLocaleString('en-US')) : v ?? '—';
function renderStats(stats, summary) {
  $('model-name').textContent = state.model ? `— ${state.model}` : '';
  const rows = [];
  const section = (t) => rows.push(`<tr><th colspan="2">${t}</th></tr>`);
  const row = (k, v, id) => rows.push(`<tr${id ? ` data-stat="${id}"` : ''}><td>${k}</td><td>${v}</td></tr>`);
  const input = (stats || summary)?.input;
  if (input) {
    section('Input (repaired)');
    row('vertices', fmt(input.vertices), 'input.vertices');
    row('faces', fmt(input.faces), 'input.faces');
    row('components', fmt(input.components));
    row('boundary loops', fmt(input.boundary_loops));
    row('Euler characteristic', fmt(input.euler_characteristic));
    // One row per kind of repair made on load (a long comma list wrapped badly in the panel).
    const rep = Object.entries(input.repairs || {}).filter(([, v]) => v);
    if (rep.length) section('Repaired on load');
    for (const [k, v] of rep) row(k.replace(/_/g, ' '), fmt(v), `input.repairs.${k}`);
  }
  if (stats) {
    const o = stats.output;
    section(`Result (${stats.mode}${o.quads_only ? ', pure quads' : ''})`);
    row('vertices', `${fmt(o.vertices)} <small>(target ${fmt(o.target_vertices)})</small>`, 'output.vertices');
    row('faces', fmt(o.faces), 'output.faces');
    const pct = o.faces ? ` (${((100 * o.quads) / o.faces).toFixed(1)} %)` : '';
    row('quads', fmt(o.quads) + pct, 'output.quads');
    row('triangles', fmt(o.triangles));
    row('other polygons', fmt(o.other_polygons));
    if (o.repaired_cells > 0)
      row('repaired cells', `${fmt(o.repaired_cells)} <small>(${fmt(100 * o.repaired_area_fraction, 1)} % of the area)</small>`, 'output.repaired_cells');
    row('boundary edges', fmt(o.boundary_edges));
    row('non-manifold edges', fmt(o.nonmanifold_edges));
    row('components / Euler', `${fmt(o.components)} / ${fmt(o.euler_characteristic)}`);
    if (o.note) rows.push(`<tr><td colspan="2" class="note">${o.note.replace(/</g, '&lt;')}</td></tr>`);
    section('Lines');
    row('dense lines', fmt(stats.dense.lines));
    row('nodes', fmt(stats.dense.nodes));
    row('spacing', fmt(stats.dense.spacing, 4));
    if (stats.dense.working_mesh_faces > 0) row('working mesh triangles', fmt(stats.dense.working_mesh_faces));
    if (stats.dense.pieces > stats.dense.lines) row('line pieces', fmt(stats.dense.pieces));
    row('eliminated pieces', fmt(stats.eliminated_lines));
    row('singularities', fmt(stats.singularities));
    const cr = stats.input.creases;
    if (cr && cr.count > 0)
      row(
        'creases',
        `${fmt(cr.count)} curves, ${fmt(cr.corners)} corners <small>(length ${fmt(cr.length, 2)} × diagonal${cr.marked_edges > 0 ? `; ${fmt(cr.marked_edges)} edges marked in the file` : ''})</small>`,
        'input.creases',
      );
    if (stats.quality) {
      const q = stats.quality;
      section('Quality');
      row('quad fraction', fmt(100 * q.quad_fraction, 1) + ' %');
      row('irregular interior vertices', fmt(q.irregular_vertices));
      row('mean |corner − 90°|', fmt(q.angle_deviation_deg, 1) + '°');
      row('min corner angle', fmt(q.min_angle_deg, 1) + '°');
      row('alignment to curvature', stats.metrics_pending ? 'measured on release' : fmt(q.alignment_deg, 1) + '°');
      if (q.creases_kept !== undefined)
        row('creases kept', stats.metrics_pending ? 'measured on release' : fmt(100 * q.creases_kept, 1) + ' %', 'quality.creases_kept');
    }
    section('Error (/ diagonal)');
    if (stats.metrics_pending) {
      row('distance', 'measured on release');
    } else {
      row('Hausdorff', fmt(stats.error.hausdorff, 5));
      row('mean', fmt(stats.error.mean, 5));
      row('RMS', fmt(stats.error.rms, 5));
    }
    section('Time (ms, WebAssembly)');
    for (const s of [...STAGES, 'total']) if (stats.timings_ms[s] > 0 || s === 'total') row(s.replace('_', ' '), fmt(stats.timings_ms[s], 1));
    if (stats.timings_ms.retarget > 0) row('last retarget', fmt(stats.timings_ms.retarget, 1));
    if (state.timings.dropToResult) row('file → result (page)', fmt(state.timings.dropToResult, 0));
    row('wasm heap (MB)', fmt(stats.peak_memory_mb, 0));
  }
  $('stats').innerHTML = rows.join('');
}

// ---- the pipeline ----
function remeshOptions() {
  return {
    targetVertices: params.targetVertices,
    spacing: params.spacing,
    alphaN: params.alphaN,
    alphaV: params.alphaV,
    mode: params.mode,
    quadsOnly: params.quadsOnly,
    creaseAngle: params.creaseAngle,
  };
}

function showResult(msg) {
  viewer.setResult(msg.buffers);
  state.stats = msg.stats;
  state.results++;
  state.lastError = null;
  // An older error or warning no longer applies; a result that misses its
  // target says so where the user looks, with the reason (output.note).
  if (['error', 'warning'].includes($('message').className)) $('message').hidden = true;
  const o = msg.stats.output;
  if (!o.target_reached)
    showMessage(`${o.vertices.toLocaleString('en-US')} vertices for a target of ${o.target_vertices.toLocaleString('en-US')}${o.note ? `: ${o.note}` : ''}`, 'warning');
  renderStats(msg.stats, state.summary);
  for (const id of ['export-obj', 'export-glb']) $(id).disabled = false;
}

async function openModel(name, bytes, resources = []) {
  const t0 = performance.now();
  resetProgress(`Remeshing ${name}`, STAGES);
  setBusy(true);
  try {
    const loaded = await client.load(name, bytes, resources);
    const previous = { model: state.model, summary: state.summary };
    state.model = name;
    state.summary = loaded.stats;
    viewer.beginModel(loaded.buffers.input);
    renderStats(null, loaded.stats);
    try {
      const msg = await client.remesh(remeshOptions());
      state.timings.dropToResult = performance.now() - t0;
      showResult(msg);
    } catch (e) {
      // A failed or cancelled remesh of the new model: back to the previous
      // model and its result (the client reverts the worker to it too). With
      // no previous result the new model stays, to retry with other options.
      if (state.stats) {
        Object.assign(state, previous);
        viewer.abandonModel();
        renderStats(state.stats, state.summary);
      }
      throw e;
    }
  } catch (e) {
    fail(e);
  } finally {
    setBusy(false);
  }
}

async function runRemesh() {
  if (!state.summary) return;
  const t0 = performance.now();
  resetProgress('Remeshing', STAGES.slice(2));
  setBusy(true);
  try {
    const msg = await client.remesh(remeshOptions());
    state.timings.remesh = performance.now() - t0;
    showResult(msg);
  } catch (e) {
    fail(e);
  } finally {
    setBusy(false);
  }
}

let retargeting = null; // the target being computed
let retargetWanted = null; // the latest request asked for meanwhile: {metrics}
async function retarget({ metrics = true } = {}) {
  if (!state.summary) return;
  if (retargeting !== null) {
    // A measured request (release) outranks a fast one (drag) queued before it.
    retargetWanted = { metrics: metrics || (retargetWanted && retargetWanted.metrics) };
    return;
  }
  const current = state.stats && state.stats.output.target_vertices === params.targetVertices;
  if (current && (!metrics || !state.stats.metrics_pending)) return;
  retargeting = params.targetVertices;
  const t0 = performance.now();
  resetProgress('Retargeting', metrics ? ['elimination', 'extraction', 'metrics'] : ['elimination', 'extraction']);
  setBusy(true);
  try {
    const msg = await client.retarget(retargeting, { metrics });
    state.timings.retarget = performance.now() - t0;
    state.retargets.push({ target: retargeting, vertices: msg.stats.output.vertices, metrics: !msg.stats.metrics_pending, ms: state.timings.retarget });
    showResult(msg);
  } catch (e) {
    fail(e);
  } finally {
    retargeting = null;
    setBusy(false);
  }
  if (retargetWanted !== null) {
    const wanted = retargetWanted;
    retargetWanted = null;
    retarget(wanted);
  }
}

// ---- files: button and drag-and-drop ----
const MESH = /\.(obj|gltf|glb|stl|ply)$/i;
async function openFiles(fileList) {
  const files = [...fileList];
  const main = files.find((f) => MESH.test(f.name));
  if (!main) {
    fail({ name: 'InvalidInputError', message: `${files.map((f) => f.name).join(', ') || 'nothing'}: not a mesh file (expected .obj, .gltf, .glb, .stl or .ply)` });
    return;
  }
  const resources = [];
  for (const f of files) if (f !== main) resources.push({ name: f.name, bytes: await f.arrayBuffer() });
  await openModel(main.name, await main.arrayBuffer(), resources);
}
$('open').addEventListener('click', () => $('file-input').click());
$('file-input').addEventListener('change', async (e) => {
  const files = e.target.files;
  if (files && files.length) await openFiles(files);
  e.target.value = '';
});
let dragDepth = 0;
window.addEventListener('dragenter', (e) => {
  e.preventDefault();
  dragDepth++;
  $('drop-overlay').hidden = false;
});
window.addEventListener('dragleave', () => {
  if (--dragDepth <= 0) {
    dragDepth = 0;
    $('drop-overlay').hidden = true;
  }
});
window.addEventListener('dragover', (e) => e.preventDefault());
window.addEventListener('drop', (e) => {
  e.preventDefault();
  dragDepth = 0;
  $('drop-overlay').hidden = true;
  if (e.dataTransfer?.files?.length) openFiles(e.dataTransfer.files);
});

// ---- export ----
async function download(format, ext, mime, suffix = '-quad') {
  try {
    const bytes = await client.exportFile(format);
    const base = (state.model || 'model').replace(/\.[^.]+$/, '');
    const blob = new Blob([bytes], { type: mime });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `${base}${suffix}.${ext}`;
    document.body.appendChild(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 10000);
  } catch (e) {
    fail(e);
  }
}
$('export-obj').addEventListener('click', () => download('obj', 'obj', 'text/plain'));
$('export-glb').addEventListener('click', () => download('glb', 'glb', 'model/gltf-binary'));

// ---- the default model ----
function bunnyObj() {
  const lines = [];
  for (const p of bunny.positions) lines.push(`v ${p[0]} ${p[1]} ${p[2]}`);
  for (const c of bunny.cells) lines.push(`f ${c[0] + 1} ${c[1] + 1} ${c[2] + 1}`);
  return new TextEncoder().encode(lines.join('\n') + '\n').buffer;
}
renderStats(null, null);
openModel('bunny.obj', bunnyObj());
