import { defineConfig } from 'vite';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const models = path.resolve(here, '..', 'models');

// Ships the generated models of ../models as /models/*.obj (used by the
// component demo and handy for users), in dev and in the build.
function shippedModels() {
  const files = () => (fs.existsSync(models) ? fs.readdirSync(models).filter((f) => /\.(obj|gltf|glb|bin)$/i.test(f)) : []);
  return {
    name: 'aq-shipped-models',
    configureServer(server) {
      server.middlewares.use('/models/', (req, res, next) => {
        const f = decodeURIComponent((req.url || '').split('?')[0]).replace(/^\/+/, '');
        if (!files().includes(f)) return next();
        res.setHeader('Content-Type', 'text/plain');
        fs.createReadStream(path.join(models, f)).pipe(res);
      });
    },
    generateBundle() {
      for (const f of files()) this.emitFile({ type: 'asset', fileName: `models/${f}`, source: fs.readFileSync(path.join(models, f)) });
    },
  };
}

// The site: the app at / (index.html), the web component module at
// /aniso-quad.js (stable name, its worker and wasm under assets/ beside it)
// and a demo page of the component (component.html). The worker is an ES
// module worker so it can import the ES6 emscripten glue (web/wasm/, built by
// scripts/build_wasm.sh).
export default defineConfig({
  base: './',
  plugins: [shippedModels()],
  worker: { format: 'es' },
  build: {
    target: 'es2022',
    chunkSizeWarningLimit: 2000,
    rollupOptions: {
      input: {
        index: path.resolve(here, 'index.html'),
        component: path.resolve(here, 'component.html'),
        'aniso-quad': path.resolve(here, 'src/aniso-quad.js'),
      },
      preserveEntrySignatures: 'exports-only',
      output: {
        entryFileNames: (chunk) => (chunk.name === 'aniso-quad' ? 'aniso-quad.js' : 'assets/[name]-[hash].js'),
      },
    },
  },
  server: { host: '127.0.0.1' },
  preview: { host: '127.0.0.1' },
});
