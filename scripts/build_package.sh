#!/usr/bin/env bash
# Builds the distributable <aniso-quad> package in web/package (npm name
# "aniso-quad"): web/package/dist/{aniso-quad.js, worker.js, aniso_quad.wasm}
# from web/src and the wasm module in web/wasm (scripts/build_wasm.sh).
#   scripts/build_package.sh             build web/package/dist
#   scripts/build_package.sh --pack DIR  also `npm pack` it into DIR; prints the tarball path
# Consumers: npm install /path/to/aniso-quad-<version>.tgz, then
#   <script type="module" src="node_modules/aniso-quad/dist/aniso-quad.js"></script>
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WEB="$ROOT/web"
PACK_DIR=""
if [ "${1:-}" = "--pack" ]; then
  PACK_DIR="${2:?--pack needs a folder}"
fi

if [ ! -f "$WEB/wasm/aniso_quad.js" ] || [ ! -f "$WEB/wasm/aniso_quad.wasm" ]; then
  echo "build_package: web/wasm missing: run scripts/build_wasm.sh" >&2
  exit 1
fi
if [ ! -x "$WEB/node_modules/.bin/vite" ]; then
  (cd "$WEB" && npm ci --no-audit --no-fund --loglevel=error)
fi
# Vite's notes that fs/path in the emscripten glue are externalized for the
# browser are expected (that code only runs under node): filter them.
(cd "$WEB" && npx vite build --config vite.package.config.js 2>&1 | grep -v 'has been externalized for browser compatibility' || true)
for f in aniso-quad.js worker.js aniso_quad.wasm; do
  test -f "$WEB/package/dist/$f" || { echo "build_package: web/package/dist/$f was not produced" >&2; exit 1; }
done
echo "build_package: package built in $WEB/package/dist" >&2

if [ -n "$PACK_DIR" ]; then
  mkdir -p "$PACK_DIR"
  PACK_DIR="$(cd "$PACK_DIR" && pwd)"
  tgz="$(cd "$WEB/package" && npm pack --silent --pack-destination "$PACK_DIR" | tail -n 1)"
  echo "$PACK_DIR/$tgz"
fi
