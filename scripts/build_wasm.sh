#!/usr/bin/env bash
# Builds the WebAssembly module (web/wasm/aniso_quad.js + aniso_quad.wasm)
# with Debian's emscripten. Idempotent: re-running only rebuilds what changed.
#   scripts/build_wasm.sh [BUILD_DIR]     (default: build-wasm)
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="${1:-$ROOT/build-wasm}"
JOBS="${JOBS:-2}"

if ! command -v emcmake >/dev/null 2>&1; then
  echo "build_wasm: emscripten missing, installing it (apt-get install emscripten)" >&2
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq && apt-get install -y -qq emscripten >/dev/null
  else
    echo "build_wasm: run as root or install emscripten" >&2
    exit 1
  fi
fi
# Debian's emcc runs its JS tools with node and needs the system modules.
export NODE_PATH="${NODE_PATH:-/usr/share/nodejs}"

if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  emcmake cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release \
    -DAQ_WASM_OUTPUT_DIR="$ROOT/web/wasm" >/dev/null
fi
cmake --build "$BUILD" -j"$JOBS" --target aniso_quad
ls -l "$ROOT/web/wasm/aniso_quad.js" "$ROOT/web/wasm/aniso_quad.wasm"
