// Loads the wasm module (web/wasm/aniso_quad.js) under node and wraps it in
// the same Remesher class the web worker uses.
import fs from 'node:fs';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(here, '..', '..');
export const wasmDir = process.env.AQ_WASM_DIR || path.join(repoRoot, 'web', 'wasm');

export function wasmAvailable() {
  return fs.existsSync(path.join(wasmDir, 'aniso_quad.js')) && fs.existsSync(path.join(wasmDir, 'aniso_quad.wasm'));
}

export async function createRemesher() {
  // An EXPORT_ES6 emscripten module run under node expects these CommonJS globals.
  globalThis.__dirname ??= wasmDir;
  globalThis.require ??= createRequire(import.meta.url);
  const { default: factory } = await import(pathToFileURL(path.join(wasmDir, 'aniso_quad.js')).href);
  const { Remesher } = await import(pathToFileURL(path.join(repoRoot, 'web', 'src', 'remesher.js')).href);
  const wasmBinary = fs.readFileSync(path.join(wasmDir, 'aniso_quad.wasm'));
  return Remesher.create(factory, { wasmBinary });
}
