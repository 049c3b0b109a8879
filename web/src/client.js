// Promise API over the remeshing worker, shared by the page and the web
// component. Requests are answered in order; cancel() terminates the worker
// (the only way to stop a synchronous wasm run), starts a fresh one and
// restores the last good model into it on the next request.

export class RemeshClient extends EventTarget {
  /** makeWorker: () => Worker (so bundlers can resolve the worker URL at the call site). */
  constructor(makeWorker) {
    super();
    this.makeWorker = makeWorker;
    this.nextId = 1;
    this.pending = new Map();
    this.lastModel = null; // {name, bytes: ArrayBuffer copy, resources}
    this.lastOptions = null;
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
      p.reject(Object.assign(new Error(msg.message), { name: msg.name || 'Error' }));
      if (msg.fatal) this.restart();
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

  rawLoad(model) {
    const bytes = model.bytes.slice(0);
    const resources = model.resources.map((r) => ({ name: r.name, bytes: r.bytes.slice(0) }));
    return this.send({ type: 'load', name: model.name, bytes, resources }, [bytes, ...resources.map((r) => r.bytes)]);
  }

  /** Loads file bytes (ArrayBuffer); resources: [{name, bytes: ArrayBuffer}] for a .gltf. */
  async load(name, bytes, resources = []) {
    const model = { name, bytes: bytes.slice(0), resources: resources.map((r) => ({ name: r.name, bytes: r.bytes.slice(0) })) };
    this.needsRestore = false;
    const msg = await this.rawLoad(model);
    this.lastModel = model;
    this.lastOptions = null;
    return msg;
  }

  async remesh(options) {
    await this.restore();
    const msg = await this.send({ type: 'remesh', options });
    this.lastOptions = { ...options };
    return msg;
  }

  async retarget(targetVertices) {
    await this.restore();
    const msg = await this.send({ type: 'retarget', targetVertices });
    if (this.lastOptions) this.lastOptions.targetVertices = targetVertices;
    return msg;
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
    for (const p of this.pending.values()) p.reject(err);
    this.pending.clear();
    this.start();
    this.needsRestore = true;
  }

  dispose() {
    this.worker.terminate();
    this.pending.clear();
  }
}
