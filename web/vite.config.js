import { defineConfig } from 'vite';

// The app lives at / (index.html). The worker is an ES module worker so it can
// import the ES6 emscripten glue (web/wasm/aniso_quad.js, built by
// scripts/build_wasm.sh).
export default defineConfig({
  base: './',
  worker: { format: 'es' },
  build: { target: 'es2022', chunkSizeWarningLimit: 2000 },
  server: { host: '127.0.0.1' },
  preview: { host: '127.0.0.1' },
});
