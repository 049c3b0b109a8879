// Thin JavaScript wrapper over the embind Remesher (wasm_bindings/bindings.cpp).
// Pure ES module with no browser dependency: the web worker and the node
// tests both use it. C++ errors come back as JSON and are rethrown here as
// Error objects named after the C++ class (InvalidInputError, IOError, ...),
// with the same message as the command-line tool.

export class AnisoQuadError extends Error {
  constructor(name, message) {
    super(message);
    this.name = name;
  }
}

function unwrap(text) {
  const value = JSON.parse(text);
  if (value && value.exception) throw new AnisoQuadError(value.exception.name, value.exception.message);
  return value;
}

const FORMATS = ['obj', 'gltf', 'glb', 'stl', 'ply'];

/** 'obj' | 'gltf' | 'glb' | 'stl' | 'ply' | '' (unknown: sniffed from the bytes) from a file name. */
export function formatOf(name) {
  const m = /\.([a-z0-9]+)$/i.exec(name || '');
  const ext = m ? m[1].toLowerCase() : '';
  return FORMATS.includes(ext) ? ext : '';
}

export class Remesher {
  /** factory: the module's default export (createAnisoQuad); moduleOptions e.g. {wasmBinary}. */
  static async create(factory, moduleOptions = {}) {
    const module = await factory(moduleOptions);
    return new Remesher(module);
  }

  constructor(module) {
    this.module = module;
    this.native = new module.Remesher();
  }

  /** fn(stage, fraction) is called synchronously from the pipeline; return false to cancel. */
  onProgress(fn) {
    this.native.setProgressCallback(fn || undefined);
  }

  /** Bytes of a file referenced by a .gltf (e.g. its .bin), by URI or base name. */
  addResource(uri, bytes) {
    this.native.addResource(uri, toBytes(bytes));
  }

  clearResources() {
    this.native.clearResources();
  }

  /** Parses + repairs a mesh file. Returns the summary; throws AnisoQuadError. */
  load(bytes, name = 'model', format = '') {
    return unwrap(this.native.load(toBytes(bytes), name, format || formatOf(name)));
  }

  /** options: {targetVertices, spacing, alphaN, alphaV, mode, quadsOnly, creaseAngle (degrees,
   * 0 = off), maxTriangles, maxMemoryMb}
   * (the last two: the resource guards' limits). Returns the statistics. */
  remesh(options = {}) {
    return unwrap(this.native.remesh(JSON.stringify(options)));
  }

  /** New vertex target on the current lines. Returns the statistics. */
  retarget(targetVertices) {
    return unwrap(this.native.retarget(Math.round(targetVertices)));
  }

  /** The same without the distance / alignment metrics (a few ms: for a
   * slider); the statistics carry metrics_pending = true until measure(). */
  retargetFast(targetVertices) {
    return unwrap(this.native.retargetFast(Math.round(targetVertices)));
  }

  /** Whether the last retarget remeshed (another dense bucket, or uniform
   * mode): its field and singularities are new too. */
  retargetRemeshed() {
    return this.native.retargetRemeshed();
  }

  /** Runs the metrics stage on the current result. Returns the statistics. */
  measure() {
    return unwrap(this.native.measure());
  }

  stats() {
    return JSON.parse(this.native.statsJson());
  }

  summary() {
    return JSON.parse(this.native.summaryJson());
  }

  /** The repaired input: {positions: Float64Array (input units), triangles: Int32Array}. */
  input() {
    return { positions: this.native.inputPositions(), triangles: this.native.inputTriangles() };
  }

  /** The polygon result plus its triangulation (inside non-convex faces too) and unique edges. */
  result() {
    const n = this.native;
    return {
      positions: n.resultPositions(),
      faceOffsets: n.resultFaceOffsets(),
      faceIndices: n.resultFaceIndices(),
      triangles: n.resultTriangles(),
      triangleFaceSizes: n.resultTriangleFaceSizes(),
      triangleRepaired: n.resultTriangleRepaired(),
      edges: n.resultEdges(),
    };
  }

  /** Dense lines: {positions, offsets, family, kept, groups}. */
  lines() {
    return this.native.lines();
  }

  /** Cross-field segments: {positions, offsets, family, kept, groups}. */
  field() {
    return this.native.field();
  }

  /** Detected crease curves: {positions, offsets, ...} (no lines with creases off). */
  creases() {
    return this.native.creases();
  }

  /** {positions: Float64Array, indices: Float32Array}. */
  singularities() {
    return this.native.singularities();
  }

  /** File bytes of the result: 'obj' (polygons), 'gltf' or 'glb'. */
  exportMesh(format = 'obj') {
    const bytes = this.native.exportMesh(format);
    if (!bytes) throw new AnisoQuadError('IOError', `cannot export the result as ${format}`);
    return bytes;
  }

  exportLines() {
    return this.native.exportLines();
  }

  exportField() {
    return this.native.exportField();
  }

  delete() {
    if (this.native) this.native.delete();
    this.native = null;
  }
}

function toBytes(data) {
  if (data instanceof Uint8Array) return data;
  if (data instanceof ArrayBuffer) return new Uint8Array(data);
  if (ArrayBuffer.isView(data)) return new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
  if (typeof data === 'string') return new TextEncoder().encode(data);
  throw new TypeError('expected bytes (Uint8Array or ArrayBuffer)');
}

/** Every ArrayBuffer inside a (nested) result object, for postMessage transfer lists. */
export function transferables(value, out = []) {
  if (!value) return out;
  if (ArrayBuffer.isView(value)) {
    if (!out.includes(value.buffer)) out.push(value.buffer);
  } else if (value instanceof ArrayBuffer) {
    if (!out.includes(value)) out.push(value);
  } else if (typeof value === 'object') {
    for (const v of Object.values(value)) transferables(v, out);
  }
  return out;
}
