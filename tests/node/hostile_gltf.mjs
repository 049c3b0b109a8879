// Hostile glTF / GLB files for the wasm and browser tests (issue 17), made
// here rather than committed: the deep ones are megabytes. The mesh under the
// nodes is a closed latitude-longitude sphere, so a file that loads also remeshes.

// A sphere of nu x nv quads split in triangles, poles shared: closed and manifold.
function sphere(nu = 24, nv = 12) {
  const positions = [0, 0, 1];
  for (let j = 1; j < nv; ++j)
    for (let i = 0; i < nu; ++i) {
      const theta = (Math.PI * j) / nv;
      const phi = (2 * Math.PI * i) / nu;
      positions.push(Math.sin(theta) * Math.cos(phi), Math.sin(theta) * Math.sin(phi), Math.cos(theta));
    }
  positions.push(0, 0, -1);
  const south = positions.length / 3 - 1;
  const ring = (j, i) => 1 + (j - 1) * nu + (i % nu);
  const indices = [];
  for (let i = 0; i < nu; ++i) indices.push(0, ring(1, i), ring(1, i + 1));
  for (let j = 1; j + 1 < nv; ++j)
    for (let i = 0; i < nu; ++i) {
      indices.push(ring(j, i), ring(j + 1, i), ring(j + 1, i + 1));
      indices.push(ring(j, i), ring(j + 1, i + 1), ring(j, i + 1));
    }
  for (let i = 0; i < nu; ++i) indices.push(south, ring(nv - 1, i + 1), ring(nv - 1, i));
  return { positions: new Float32Array(positions), indices: new Uint16Array(indices) };
}

export const sphereTriangles = 2 * 24 * 11;

// The binary buffer and the glTF objects of the sphere mesh.
function sphereDocument() {
  const { positions, indices } = sphere();
  // Chunk and view ends 4-byte aligned (GLB requires it).
  const bin = new Uint8Array((positions.byteLength + indices.byteLength + 3) & ~3);
  bin.set(new Uint8Array(positions.buffer), 0);
  bin.set(new Uint8Array(indices.buffer), positions.byteLength);
  const doc = {
    asset: { version: '2.0' },
    meshes: [{ primitives: [{ attributes: { POSITION: 0 }, indices: 1 }] }],
    bufferViews: [
      { buffer: 0, byteOffset: 0, byteLength: positions.byteLength },
      { buffer: 0, byteOffset: positions.byteLength, byteLength: indices.byteLength },
    ],
    accessors: [
      { bufferView: 0, componentType: 5126, count: positions.length / 3, type: 'VEC3', min: [-1, -1, -1], max: [1, 1, 1] },
      { bufferView: 1, componentType: 5123, count: indices.length, type: 'SCALAR' },
    ],
  };
  return { doc, bin };
}

/** .gltf bytes (buffer as a data URI); `edit(doc)` adds nodes, scenes, extras. */
export function gltf(edit, { rawTail = '' } = {}) {
  const { doc, bin } = sphereDocument();
  edit(doc);
  doc.buffers = [{ byteLength: bin.length, uri: `data:application/octet-stream;base64,${Buffer.from(bin).toString('base64')}` }];
  let text = JSON.stringify(doc);
  if (rawTail) text = text.slice(0, -1) + rawTail + '}';
  return new TextEncoder().encode(text);
}

/** .glb bytes of the same document (buffer 0 in the BIN chunk). */
export function glb(edit) {
  const { doc, bin } = sphereDocument();
  edit(doc);
  doc.buffers = [{ byteLength: bin.length }];
  let json = JSON.stringify(doc);
  while (json.length % 4) json += ' ';
  const jsonBytes = new TextEncoder().encode(json);
  const total = 12 + 8 + jsonBytes.length + 8 + bin.length;
  const out = new Uint8Array(total);
  const view = new DataView(out.buffer);
  out.set([0x67, 0x6c, 0x54, 0x46], 0); // glTF
  view.setUint32(4, 2, true);
  view.setUint32(8, total, true);
  view.setUint32(12, jsonBytes.length, true);
  view.setUint32(16, 0x4e4f534a, true);
  out.set(jsonBytes, 20);
  view.setUint32(20 + jsonBytes.length, bin.length, true);
  view.setUint32(24 + jsonBytes.length, 0x004e4942, true);
  out.set(bin, 28 + jsonBytes.length);
  return out;
}

/** A chain of `depth` nodes, root first, the leaf holding the mesh. */
export function chain(depth) {
  return (doc) => {
    doc.nodes = Array.from({ length: depth }, (_, i) => (i + 1 < depth ? { children: [i + 1] } : { mesh: 0 }));
    doc.scenes = [{ nodes: [0] }];
    doc.scene = 0;
  };
}

/** `width` roots, each a chain of `depth` nodes ending in a mesh instance moved along x. */
export function wideAndDeep(width, depth) {
  return (doc) => {
    doc.nodes = [];
    doc.scenes = [{ nodes: [] }];
    for (let r = 0; r < width; ++r) {
      doc.scenes[0].nodes.push(doc.nodes.length);
      for (let i = 0; i < depth; ++i) {
        const n = doc.nodes.length;
        doc.nodes.push(i + 1 < depth ? { children: [n + 1] } : { mesh: 0, translation: [3 * r, 0, 0] });
      }
    }
  };
}

/** Node i has node i + 1 as its child twice: 2^levels paths to the last node (the mesh, or none). */
export function sharedDag(levels, { mesh = true } = {}) {
  return (doc) => {
    doc.nodes = Array.from({ length: levels }, (_, i) => ({ children: [i + 1, i + 1] }));
    doc.nodes.push(mesh ? { mesh: 0 } : {});
    doc.scenes = [{ nodes: [0] }];
  };
}

/** `depth` nested arrays as JSON text (for an "extras" member). */
export function nestedArrays(depth) {
  return '['.repeat(depth) + ']'.repeat(depth);
}

/** The sphere under one node, with asset fields replaced. */
export function withAsset(asset) {
  return (doc) => {
    chain(1)(doc);
    doc.asset = asset;
  };
}
