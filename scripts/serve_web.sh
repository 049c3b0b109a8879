#!/usr/bin/env bash
# Builds the web site (npm deps, wasm, Vite) and serves it on
# http://127.0.0.1:${PORT:-8080}/ (the app at /, the web component at
# /aniso-quad.js, its demo at /component.html). Called by ./run.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$ROOT/scripts/setup.sh" --web >&2
"$ROOT/scripts/build_web.sh" >&2
export PORT="${PORT:-8080}"
exec node "$ROOT/web/serve.mjs" "$ROOT/web/dist"
