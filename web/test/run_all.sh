#!/usr/bin/env bash
# Runs the web-side tests: node tests of the wasm module (tests/node) and the
# browser end-to-end tests (web/test) in Debian's Chromium.
#   web/test/run_all.sh            builds what is missing first (npm deps, wasm, site)
#   NO_BUILD=1 web/test/run_all.sh  use the existing web/wasm and web/dist
# (the package in web/package/dist is always rebuilt from web/src: seconds).
# Environment passed to the tests: AQ_SHARED_MODELS, ANISOQUAD (native CLI for
# parity checks), CHROMIUM, AQ_SCREENSHOTS.
set -euo pipefail
WEB="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
ROOT="$(cd "$WEB/.." && pwd)"

if [ -z "${NO_BUILD:-}" ]; then
  "$ROOT/scripts/build_web.sh"
fi
# The npm package of the web component (a couple of seconds; needs web/wasm only).
"$ROOT/scripts/build_package.sh"
CHROMIUM="${CHROMIUM:-/usr/bin/chromium}"
if [ ! -x "$CHROMIUM" ] && [ "$(id -u)" = 0 ]; then
  echo "run_all: installing Debian's chromium for the browser tests" >&2
  apt-get update -qq && apt-get install -y -qq chromium >/dev/null
fi
export CHROMIUM
# The native CLI for the parity checks: the one ./test builds, unless given.
if [ -z "${ANISOQUAD:-}" ] && [ -x "$ROOT/build/cli/anisoquad" ]; then
  export ANISOQUAD="$ROOT/build/cli/anisoquad"
fi

cd "$ROOT"
# One node test run over both folders: one summary for CI to read. Two files at a time: most of
# a browser test is waiting on its worker (one core), so two cores run the suite in 170 s
# instead of 290 s.
node --test --test-reporter=spec --test-concurrency=2 tests/node/ web/test/browser.test.mjs web/test/component.test.mjs
