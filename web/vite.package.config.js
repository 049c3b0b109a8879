import { defineConfig } from 'vite';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));

// The distributable <aniso-quad> package (web/package, built by
// scripts/build_package.sh): one self-contained ES module (three.js bundled
// in, no runtime dependencies), its module worker and the wasm beside it,
// under stable names. With base './' the module finds the worker, and the
// worker the wasm, relative to import.meta.url, so the files work from any
// directory or origin the page imports them from.
export default defineConfig({
  base: './',
  publicDir: false,
  logLevel: 'warn',
  worker: {
    format: 'es',
    rollupOptions: {
      output: { entryFileNames: 'worker.js', chunkFileNames: 'worker-[name].js', assetFileNames: '[name][extname]' },
    },
  },
  build: {
    target: 'es2022',
    outDir: path.resolve(here, 'package', 'dist'),
    emptyOutDir: true,
    assetsDir: '',
    assetsInlineLimit: 0,
    chunkSizeWarningLimit: 2000,
    copyPublicDir: false,
    rollupOptions: {
      input: { 'aniso-quad': path.resolve(here, 'src/aniso-quad.js') },
      preserveEntrySignatures: 'exports-only',
      output: { entryFileNames: '[name].js', chunkFileNames: '[name].js', assetFileNames: '[name][extname]' },
    },
  },
});
