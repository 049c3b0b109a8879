#!/usr/bin/env bash
# Installs what AnisoQuad needs on Debian 12; idempotent and quick when all is present.
#   scripts/setup.sh            native build + tests
#   scripts/setup.sh --web      also emscripten, chromium and the npm packages of web/
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(build-essential cmake pkg-config libeigen3-dev libtinygltf-dev nlohmann-json3-dev libgtest-dev
          libbenchmark-dev assimp-testmodels clang-14 libclang-rt-14-dev)
if [[ "${1:-}" == "--web" ]]; then
  packages+=(emscripten chromium)
  # A nodejs that bundles npm (e.g. NodeSource's) conflicts with Debian's npm package.
  command -v node >/dev/null 2>&1 || packages+=(nodejs)
  command -v npm >/dev/null 2>&1 || packages+=(npm)
fi

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""
  [[ $(id -u) -ne 0 ]] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

if [[ "${1:-}" == "--web" && -f web/package.json ]]; then
  if [[ ! -d web/node_modules || web/package-lock.json -nt web/node_modules/.package-lock.json ]]; then
    echo "setup: installing npm packages of web/" >&2
    (cd web && (npm ci --no-audit --no-fund --loglevel=error || npm install --no-audit --no-fund --loglevel=error))
  fi
fi
