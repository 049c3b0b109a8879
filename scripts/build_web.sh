#!/usr/bin/env bash
# Builds the web site into web/dist: npm dependencies (from web/package-lock.json),
# the wasm module (scripts/build_wasm.sh) and the Vite build. Idempotent.
#   scripts/build_web.sh            wasm + site
#   SKIP_WASM=1 scripts/build_web.sh   site only (web/wasm must exist)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
WEB="$ROOT/web"

need_root_install() {
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && apt-get install -y -qq "$@" >/dev/null
  else
    echo "build_web: please install: $*" >&2
    exit 1
  fi
}
command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || need_root_install nodejs npm
NODE_MAJOR="$(node -p 'process.versions.node.split(".")[0]')"
if [ "$NODE_MAJOR" -lt 20 ]; then
  echo "build_web: node $(node --version) is too old for Vite (needs >= 20.19)" >&2
  exit 1
fi

# npm dependencies: reinstall only when the lock file changed.
STAMP="$WEB/node_modules/.aq-lock-stamp"
if [ ! -f "$STAMP" ] || ! cmp -s "$WEB/package-lock.json" "$STAMP"; then
  (cd "$WEB" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$WEB/package-lock.json" "$STAMP"
fi

if [ -z "${SKIP_WASM:-}" ]; then
  "$ROOT/scripts/build_wasm.sh"
fi
if [ ! -f "$WEB/wasm/aniso_quad.js" ]; then
  echo "build_web: web/wasm/aniso_quad.js missing: run scripts/build_wasm.sh" >&2
  exit 1
fi

# Vite's notes that fs/path in the emscripten glue are externalized for the
# browser are expected (that code only runs under node): filter them.
(cd "$WEB" && npx vite build --logLevel warn 2>&1 | grep -v 'has been externalized for browser compatibility' || true)
test -f "$WEB/dist/index.html"
echo "build_web: site built in $WEB/dist"
