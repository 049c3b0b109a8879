// The remeshing Web Worker (DESIGN.md §2 "Worker protocol"). It owns one wasm
// Remesher and answers, in order, one request at a time:
//   main → worker  {type:"load", name, bytes, resources?:[{name, bytes}], id}
//                  {type:"remesh", options, id}   {type:"retarget", targetVertices, id}
//                  {type:"export", format, id}    {type:"cancel"}
//   worker → main  {type:"ready"}  {type:"progress", stage, fraction, id}
//                  {type:"result", stage, buffers, stats, id}   (buffers transferred)
//                  {type:"export", format, bytes, id}           {type:"error", message, name, id}
// The pipeline runs synchronously, so a "cancel" cannot interrupt it: the page
// cancels by terminating this worker and starting a new one. Bad input never
// kills the worker; it answers "error" and keeps its previous state.
import createAnisoQuad from '../wasm/aniso_quad.js';
import wasmUrl from '../wasm/aniso_quad.wasm?url';
import { Remesher, AnisoQuadError, transferables } from './remesher.js';

let remesher = null;
let currentId = null;
const ready = Remesher.create(createAnisoQuad, { locateFile: () => wasmUrl }).then((r) => {
  remesher = r;
  let lastStage = '';
  let lastFraction = -1;
  let lastTime = 0;
  r.onProgress((stage, fraction) => {
    // Throttle: a message per stage change, at the end, or every 50 ms.
    const now = performance.now();
    if (stage !== lastStage || fraction >= 1 || (now - lastTime > 50 && fraction !== lastFraction)) {
      self.postMessage({ type: 'progress', stage, fraction, id: currentId });
      lastStage = stage;
      lastFraction = fraction;
      lastTime = now;
    }
    return true;
  });
  self.postMessage({ type: 'ready' });
  return r;
});
ready.catch((e) => self.postMessage({ type: 'error', name: 'InternalError', message: `cannot start WebAssembly: ${e && e.message ? e.message : e}` }));

// A retarget within the dense bucket changes only the result and which lines
// are kept; one that remeshed changes the field too.
function resultBuffers(withField = true) {
  const buffers = { result: remesher.result(), lines: remesher.lines() };
  if (withField) {
    buffers.field = remesher.field();
    buffers.singularities = remesher.singularities();
    buffers.creases = remesher.creases();
  }
  return buffers;
}

function post(message) {
  self.postMessage(message, transferables(message.buffers || message.bytes));
}

const handlers = {
  load(msg) {
    remesher.clearResources();
    for (const res of msg.resources || []) remesher.addResource(res.name, new Uint8Array(res.bytes));
    const summary = remesher.load(new Uint8Array(msg.bytes), msg.name || 'model', msg.format || '');
    remesher.clearResources();
    post({ type: 'result', stage: 'load', stats: summary, buffers: { input: remesher.input() }, id: msg.id });
  },
  remesh(msg) {
    const t0 = performance.now();
    const stats = remesher.remesh(msg.options || {});
    stats.worker_ms = performance.now() - t0;
    post({ type: 'result', stage: 'remesh', stats, buffers: resultBuffers(true), id: msg.id });
  },
  retarget(msg) {
    const t0 = performance.now();
    // metrics: false is the slider's path (stats.metrics_pending; measured on release).
    const stats = msg.metrics === false ? remesher.retargetFast(msg.targetVertices) : remesher.retarget(msg.targetVertices);
    stats.worker_ms = performance.now() - t0;
    post({ type: 'result', stage: 'retarget', stats, buffers: resultBuffers(remesher.retargetRemeshed()), id: msg.id });
  },
  export(msg) {
    const format = msg.format || 'obj';
    const bytes =
      format === 'lines' ? remesher.exportLines() : format === 'field' ? remesher.exportField() : remesher.exportMesh(format);
    post({ type: 'export', format, bytes, id: msg.id });
  },
  cancel() {
    // Nothing runs between messages; see the header.
  },
};

self.onmessage = async (event) => {
  const msg = event.data || {};
  await ready;
  const handler = handlers[msg.type];
  if (!handler) {
    self.postMessage({ type: 'error', name: 'UsageError', message: `unknown message type '${msg.type}'`, id: msg.id });
    return;
  }
  currentId = msg.id ?? null;
  try {
    handler(msg);
  } catch (e) {
    // An error the core raised leaves the module usable; anything else (a wasm
    // trap, an abort) may not: ask the page for a fresh worker.
    const fatal = !(e instanceof AnisoQuadError);
    const message = fatal ? `internal error on ${msg.name || msg.type}: ${e.message || e}` : e.message;
    self.postMessage({ type: 'error', name: fatal ? 'InternalError' : e.name, message, stage: msg.type, fatal, id: msg.id });
  } finally {
    currentId = null;
  }
};
