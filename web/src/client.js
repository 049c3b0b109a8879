// Promise API over the remeshing worker, shared by the page and the web
// component. Requests are answered in order; cancel() terminates the worker
// (the only way to stop a synchronous wasm run), starts a fresh one and
// restores the last good model into it on the next request.
//
// "Good" is the model and options of the last result (remesh or retarget
// that succeeded). A failed remesh/retarget, a cancel or a worker restart
// returns the client to it: the next request first reloads and remeshes that
// model (same result as before), so a failing run never leaves the worker on
// a half-computed or different model while the page still shows the good
// result. Before any result there is nothing to return to: the loaded model
// stays, so the caller may retry with other options.

export class RemeshClient extends EventTarget {
  /** makeWorker: () => Worker (so bundlers can resolve the worker URL at the call site). */
  constructor(makeWorker) {
    super();
    this.makeWorker = makeWorker;
    this.nextId = 1;
    this.pending = new Map();
    this.lastModel = null; // what requests run on: {name, bytes: ArrayBuffer copy, resources}
    this.lastOptions = null;
    this.good = null; // {model, options} of the last result
    this.needsRestore = false;
    this.busy = false;
    this.start();
  }

  start() {
    this.worker = this.makeWorker();
    this.ready = new Promise((resolve, reject) => {
      this.readyResolve = resolve;
      this.readyReject = reject;
    });
    this.ready.catch(() => {}); // rejected when the worker fails or is replaced; send() reports it
    this.worker.onmessage = (e) => this.onMessage(e.data);
    this.worker.onerror = (e) => {
      e.preventDefault?.();
      const err = Object.assign(new Error(e.message || 'the remeshing worker failed'), { name: 'InternalError' });
      this.readyReject(err);
      for (const p of this.pending.values()) p.reject(err);
      this.pending.clear();
      this.dispatchEvent(new CustomEvent('error', { detail: err }));
    };
  }

  onMessage(msg) {
    if (msg.type === 'ready') {
      this.readyResolve();
      return;
    }
    if (msg.type === 'progress') {
      this.dispatchEvent(new CustomEvent('progress', { detail: msg }));
      return;
    }
    const p = this.pending.get(msg.id);
    if (msg.id == null || !p) {
      if (msg.type === 'error') this.dispatchEvent(new CustomEvent('error', { detail: Object.assign(new Error(msg.message), { name: msg.name }) }));
      return;
    }
    this.pending.delete(msg.id);
    if (msg.type === 'error') {
      if (msg.fatal) this.restart();
      p.reject(Object.assign(new Error(msg.message), { name: msg.name || 'Error' }));
    } else {
      p.resolve(msg);
    }
  }

  async send(message, transfer = []) {
    await this.ready;
    const id = this.nextId++;
    return new Promise((resolve, reject) => {
      this.pending.set(id, { resolve, reject });
      this.worker.postMessage({ ...message, id }, transfer);
    });
  }

  async restore() {
    if (!this.needsRestore) return;
    this.needsRestore = false;
    if (!this.lastModel) return;
    await this.rawLoad(this.lastModel);
    if (this.lastOptions) await this.send({ type: 'remesh', options: this.lastOptions });
  }

  // Back to the last result's model and options (see the header).
  revert() {
    if (this.good) {
      this.lastModel = this.good.model;
      this.lastOptions = { ...this.good.options };
    }
    this.needsRestore = true;
  }

  // Runs one remesh/retarget request: a success becomes the good state, a
  // failure reverts to the previous one.
  async run(message, options) {
    await this.restore();
    let msg;
    try {
      msg = await this.send(message);
    } catch (e) {
      if (!this.needsRestore) this.revert(); // a cancel or restart has reverted already
      throw e;
    }
    this.lastOptions = options;
    this.good = { model: this.lastModel, options: { ...options } };
    return msg;
  }

  rawLoad(model) {
    const bytes = model.bytes.slice(0);
    const resources = model.resources.map((r) => ({ name: r.name, bytes: r.bytes.slice(0) }));
    return this.send({ type: 'load', name: model.name, bytes, resources }, [bytes, ...resources.map((r) => r.bytes)]);
  }

  /** Loads file bytes (ArrayBuffer); resources: [{name, bytes: ArrayBuffer}] for a .gltf. */
  async load(name, bytes, resources = []) {
    const model = { name, bytes: bytes.slice(0), resources: resources.map((r) => ({ name: r.name, bytes: r.bytes.slice(0) })) };
    // A new model replaces whatever the worker holds: nothing to restore first,
    // unless this load fails (the worker may be a fresh, empty one).
    const restorePending = this.needsRestore;
    this.needsRestore = false;
    let msg;
    try {
      msg = await this.rawLoad(model);
    } catch (e) {
      if (restorePending) this.needsRestore = true;
      throw e;
    }
    this.lastModel = model;
    this.lastOptions = null;
    return msg;
  }

  async remesh(options) {
    return this.run({ type: 'remesh', options }, { ...options });
  }

  /** metrics: false skips the distance/alignment metrics (stats.metrics_pending): for a slider. */
  async retarget(targetVertices, { metrics = true } = {}) {
    return this.run({ type: 'retarget', targetVertices, metrics }, { ...(this.lastOptions || {}), targetVertices });
  }

  /** 'obj' | 'gltf' | 'glb' | 'lines' | 'field' → Uint8Array. */
  async exportFile(format) {
    await this.restore();
    const msg = await this.send({ type: 'export', format });
    return msg.bytes;
  }

  /** Stops whatever runs: terminates the worker and starts a fresh one. */
  cancel() {
    this.restart(Object.assign(new Error('cancelled'), { name: 'CancelledError' }));
  }

  // A fresh worker; the last good model is restored into it on the next request.
  restart(reason) {
    this.worker.terminate();
    const err = reason || Object.assign(new Error('the remeshing worker was restarted'), { name: 'InternalError' });
    // A request still waiting for the old worker to start fails too.
    this.readyReject(err);
    for (const p of this.pending.values()) p.reject(err);
    this.pending.clear();
    this.start();
    this.revert();
  }

  dispose() {
    this.worker.terminate();
    this.pending.clear();
  }
}
