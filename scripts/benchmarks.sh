#!/usr/bin/env bash
# Builds the benchmarks, runs them and regenerates BENCHMARKS.md:
#   * bench_pipeline (native): per-stage wall + CPU time, totals, peak memory,
#     output counts, retargeting, on ../shared/models and generated inputs;
#   * bench/wasm_bench.mjs (the wasm module under node): the same on the real
#     models, with the wasm/native ratio per stage;
#   * compare_modes: uniform vs anisotropic at equal vertex budgets.
#
#   scripts/benchmarks.sh [--quick] [--huge] [--runs N] [--no-wasm] [--wasm-dir DIR]
#                         [--build DIR] [--out FILE] [--skip-run]
#   --quick     three models, 3 runs, no 330k input, budgets 1000,2000 (instead of
#               500,1000,2000,4000)
#   --huge      also the 1M-triangle torus (slow: minutes on a loaded machine, ~1 GB),
#               run on its own (BUILD/bench-results/huge.json)
#   --skip-run  only regenerate BENCHMARKS.md from the results of the last run
#               (and a huge.json there, whichever run made it)
#   --wasm-dir  use an already built module (aniso_quad.js + .wasm) instead of
#               building one into BUILD-wasm/wasm from this tree
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
BUILD="$ROOT/build-bench"
OUT="$ROOT/BENCHMARKS.md"
QUICK=0 HUGE=0 RUNS="" WASM=1 WASM_DIR="" SKIP=0
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) QUICK=1 ;;
    --huge) HUGE=1 ;;
    --skip-run) SKIP=1 ;;
    --runs) RUNS="$2"; shift ;;
    --no-wasm) WASM=0 ;;
    --wasm-dir) WASM_DIR="$(cd "$2" && pwd)"; shift ;;
    --build) BUILD="$2"; shift ;;
    --out) OUT="$2"; shift ;;
    *) echo "usage: $0 [--quick] [--huge] [--runs N] [--no-wasm] [--wasm-dir DIR] [--build DIR] [--out FILE]" >&2
       exit 2 ;;
  esac
  shift
done
JOBS="${JOBS:-2}"
RES="$BUILD/bench-results"
mkdir -p "$RES"
MODELS="$ROOT/../shared/models"

log() { echo "benchmarks: $*" >&2; }
loadavg() { cut -d' ' -f1-3 /proc/loadavg; }

if [ "$SKIP" = 0 ]; then
# --- build -------------------------------------------------------------------
if [ ! -f "$BUILD/CMakeCache.txt" ]; then
  cmake -S "$ROOT" -B "$BUILD" -DCMAKE_BUILD_TYPE=Release >/dev/null
fi
cmake --build "$BUILD" -j"$JOBS" --target bench_pipeline compare_modes
if [ "$WASM" = 1 ] && [ -z "$WASM_DIR" ]; then
  export NODE_PATH="${NODE_PATH:-/usr/share/nodejs}"
  if [ ! -f "$BUILD-wasm/CMakeCache.txt" ]; then
    emcmake cmake -S "$ROOT" -B "$BUILD-wasm" -DCMAKE_BUILD_TYPE=Release \
      -DAQ_WASM_OUTPUT_DIR="$BUILD-wasm/wasm" >/dev/null
  fi
  cmake --build "$BUILD-wasm" -j"$JOBS" --target aniso_quad
  WASM_DIR="$BUILD-wasm/wasm"
fi

# --- run ---------------------------------------------------------------------
NATIVE_ARGS=() WASM_ARGS=() BUDGETS="500,1000,2000,4000" COMPARE_MODELS=()
if [ "$QUICK" = 1 ]; then
  NATIVE_ARGS+=(--quick --runs "${RUNS:-3}")
  WASM_ARGS+=(--models fandisk,rocker-arm,stanford-bunny --runs "${RUNS:-3}")
  BUDGETS="1000,2000"
  for m in fandisk rocker-arm cheburashka; do
    [ -f "$MODELS/$m.obj" ] && COMPARE_MODELS+=("$MODELS/$m.obj")
  done
else
  NATIVE_ARGS+=(--runs "${RUNS:-5}")
  WASM_ARGS+=(--runs "${RUNS:-5}")
fi

LOAD_START="$(loadavg)"
START="$(date -u '+%Y-%m-%d %H:%M UTC')"
log "native pipeline benchmark (load $LOAD_START)"
"$BUILD/bench/bench_pipeline" "${NATIVE_ARGS[@]}" --json "$RES/native.json" --md "$RES/native.md" >/dev/null
LOAD_NATIVE="$(loadavg)"
if [ "$WASM" = 1 ]; then
  log "wasm pipeline benchmark (load $LOAD_NATIVE)"
  AQ_WASM_DIR="$WASM_DIR" node "$ROOT/bench/wasm_bench.mjs" "${WASM_ARGS[@]}" \
    --native "$RES/native.json" --json "$RES/wasm.json" --md "$RES/wasm.md" >/dev/null
else
  echo "(wasm benchmark not run: --no-wasm)" >"$RES/wasm.md"
fi
LOAD_WASM="$(loadavg)"
log "uniform vs anisotropic (load $LOAD_WASM)"
"$BUILD/bench/compare_modes" --budgets "$BUDGETS" --out "$RES/compare.md" "${COMPARE_MODELS[@]}" >/dev/null
if [ "$HUGE" = 1 ]; then
  log "1M triangles (load $(loadavg))"
  "$BUILD/bench/bench_pipeline" --models none --generated torus-1m \
    --json "$RES/huge.json" --md "$RES/huge.md" >/dev/null
fi
LOAD_END="$(loadavg)"
MODE_FLAGS=""
if [ "$QUICK" = 1 ]; then MODE_FLAGS+=" --quick"; fi
if [ "$HUGE" = 1 ]; then MODE_FLAGS+=" --huge"; fi
cat >"$RES/conditions.sh" <<EOC
START='$START' LOAD_START='$LOAD_START' LOAD_NATIVE='$LOAD_NATIVE' LOAD_WASM='$LOAD_WASM'
LOAD_END='$LOAD_END' BUDGETS='$BUDGETS' MODE_FLAGS='$MODE_FLAGS' WASM='$WASM' WASM_DIR='$WASM_DIR'
COMMIT='$(git -C "$ROOT" rev-parse --short HEAD)'
DIRTY='$(git -C "$ROOT" status --porcelain --untracked-files=no | wc -l)'
EOC
fi  # SKIP
# shellcheck disable=SC1091
. "$RES/conditions.sh"
# Re-render the native tables from the JSON (the table layout may be newer than the run).
"$BUILD/bench/bench_pipeline" --from-json "$RES/native.json" --md "$RES/native.md" >/dev/null
if [ -f "$RES/huge.json" ]; then
  "$BUILD/bench/bench_pipeline" --from-json "$RES/huge.json" --md "$RES/huge.md" >/dev/null
fi

# --- goals of issues 5 and 9 against the figures -----------------------------
node - "$RES/native.json" "$RES/wasm.json" "$RES/huge.json" >"$RES/goals.md" <<'EOF'
const fs = require('fs');
const native = JSON.parse(fs.readFileSync(process.argv[2], 'utf8')).inputs;
if (fs.existsSync(process.argv[4])) native.push(...JSON.parse(fs.readFileSync(process.argv[4], 'utf8')).inputs);
const wasm = fs.existsSync(process.argv[3]) ? JSON.parse(fs.readFileSync(process.argv[3], 'utf8')).inputs : [];
const find = (n, mode = 'anisotropic') => native.find((r) => r.name === n && r.mode === mode);
const rows = [];
const s = (ms) => (ms / 1000).toFixed(2) + ' s';
const add = (goal, r, text) => rows.push(`| ${goal} | ${r ? text(r) : 'not measured'} |`);
const wallCpu = (r) => `${s(r.wall_ms.median)} wall, ${s(r.cpu_ms.median)} CPU (median of ${r.runs})`;
add('≤ 0.2 s native, 13k-triangle CAD part (fandisk) to 2000 vertices', find('fandisk'), wallCpu);
add('≤ 0.6 s native, 52k-triangle scan (stanford-bunny, 69k) to 2000 vertices', find('stanford-bunny'), wallCpu);
add('elimination + extraction ≤ 0.5 s at 100k triangles (torus-100k)', find('torus-100k'), (r) =>
  `${s(r.stages_ms.elimination.median + r.stages_ms.extraction.median)} wall, ` +
  `${s(r.stages_cpu_ms.elimination.median + r.stages_cpu_ms.extraction.median)} CPU`);
add('retargeting ≤ 30 ms (issue 9) / ≤ 50 ms (issue 5) at 100k triangles (torus-100k)', find('torus-100k'), (r) =>
  r.retarget.map((t) => `retarget(${t.target}): ${t.ms.median.toFixed(0)} ms wall ` +
    `(metrics ${t.metrics_ms.median.toFixed(0)} ms of it), ${t.cpu_ms.median.toFixed(0)} ms CPU`).join('; '));
add('1M triangles ≤ 15 s native, ≤ 1.5 GB (torus-1m, --huge)', find('torus-1m'), (r) =>
  `${wallCpu(r)}, peak ${r.peak_memory_mb.toFixed(0)} MB`);
const ratios = wasm.map((w) => { const n = find(w.name, w.mode); return n ? [w.name, w.cpu_ms.median / n.cpu_ms.median] : null; })
  .filter(Boolean);
rows.push(`| WASM ≤ 1.7× native (whole run, CPU time) | ${ratios.length ? ratios.map(([n, x]) => `${n} ${x.toFixed(2)}×`).join(', ') : 'not measured'} |`);
console.log('| goal | measured |\n|---|---|\n' + rows.join('\n'));
EOF

# --- BENCHMARKS.md -----------------------------------------------------------
# Hand-written notes between these markers survive regeneration.
NOTES=""
if [ -f "$OUT" ]; then
  NOTES="$(sed -n '/^<!-- notes -->$/,/^<!-- \/notes -->$/p' "$OUT")"
fi
[ -n "$NOTES" ] || NOTES="$(printf '%s\n%s\n%s' '<!-- notes -->' \
  '(Notes on the figures go here; this block is kept when the file is regenerated.)' '<!-- /notes -->')"
CPU_MODEL="$(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
{
  echo "# Benchmarks"
  echo
  echo "Regenerated by \`scripts/benchmarks.sh$MODE_FLAGS\`"
  echo "(native: \`build-bench/bench/bench_pipeline\`, wasm: \`node bench/wasm_bench.mjs\`, modes:"
  echo "\`build-bench/bench/compare_modes\`). Numbers are measurements, not assertions."
  echo
  echo "## Machine and conditions"
  echo
  echo "* run: $START, commit $COMMIT ($DIRTY tracked files modified in the working tree)"
  echo "* CPU: $CPU_MODEL, nproc = $(nproc), $(awk '/MemTotal/ {printf "%.1f GiB RAM", $2/1048576}' /proc/meminfo)"
  echo "* load average (1, 5, 15 min): start $LOAD_START; after native $LOAD_NATIVE; after wasm $LOAD_WASM; end $LOAD_END"
  echo "* node $(node --version); wasm module: $( [ "$WASM" = 1 ] && echo "${WASM_DIR#$ROOT/}" || echo 'not run')"
  echo
  echo "The machine is shared with other builds: a load average above nproc means the"
  echo "pipeline (single-threaded) waits for a core, and **wall time overstates the cost** by"
  echo "up to load/nproc. The CPU columns (user + system time of the process:"
  echo "clock_gettime(CLOCK_PROCESS_CPUTIME_ID) natively, process.cpuUsage() under node) are"
  echo "far less sensitive to the load and are the figures to compare; on an idle machine"
  echo "wall ≈ CPU. Per-stage CPU times are taken between the pipeline's progress calls."
  echo
  echo "Every native input runs in its own child process, so its peak memory (VmHWM) is its"
  echo "own; the wasm peak is the module's heap size (it only grows). Stage times are the"
  echo "pipeline's own \`timings_ms\`; the target is 2000 vertices unless noted."
  echo
  echo "## Notes"
  echo
  echo "$NOTES"
  echo
  echo "## Goals (issues 5 and 9)"
  echo
  cat "$RES/goals.md"
  echo
  echo "## Native pipeline"
  echo
  cat "$RES/native.md"
  echo
  if [ -f "$RES/huge.json" ]; then
    echo "### 1M triangles (torus-1m, one run, its own process)"
    echo
    cat "$RES/huge.md"
    echo
  fi
  echo "## WASM (node)"
  echo
  cat "$RES/wasm.md"
  echo
  echo "## Uniform vs anisotropic at equal vertex budgets (compare_modes, budgets $BUDGETS)"
  echo
  echo "RMS and Hausdorff are two-sided, relative to the bounding-box diagonal; the time"
  echo "column is wall time of one run (loaded machine)."
  echo
  cat "$RES/compare.md"
} >"$OUT"
log "wrote $OUT"
