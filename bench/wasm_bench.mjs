// WASM pipeline benchmark under node: the module the page uses (web/wasm, or
// $AQ_WASM_DIR), loaded through the same Remesher wrapper as the worker, run
// on the real models with the native benchmark's options (anisotropic, 2000
// vertices by default). Prints per-stage wall times (median of N runs), CPU
// time (process.cpuUsage), the wasm heap size and the retargeting time; given
// the native JSON (bench_pipeline --json, or a CLI --stats file) it also
// prints the wasm/native ratio per stage.
//
//   node bench/wasm_bench.mjs [--runs N] [--target N] [--models all|a,b,..] [--uniform]
//                             [--native native.json] [--json out.json] [--md out.md]
import fs from 'node:fs';
import path from 'node:path';
import { performance } from 'node:perf_hooks';
import { createRemesher, wasmAvailable, wasmDir, repoRoot } from '../tests/node/wasm_module.mjs';

const STAGES = ['load', 'clean', 'curvature', 'cross_field', 'parameterization', 'tracing',
  'elimination', 'extraction', 'metrics', 'total'];

const args = { runs: 5, target: 2000, models: 'all', uniform: false, native: '', json: '', md: '' };
for (let i = 2; i < process.argv.length; ++i) {
  const a = process.argv[i];
  const key = a.replace(/^--/, '');
  if (key === 'uniform') args.uniform = true;
  else if (key in args && i + 1 < process.argv.length) args[key] = process.argv[++i];
  else {
    console.error('usage: node bench/wasm_bench.mjs [--runs N] [--target N] [--models all|a,b] ' +
      '[--uniform] [--native native.json] [--json out.json] [--md out.md]');
    process.exit(2);
  }
}
args.runs = Math.max(1, Number(args.runs));
args.target = Number(args.target);

function summary(values) {
  const v = [...values].sort((a, b) => a - b);
  if (!v.length) return { min: 0, median: 0, max: 0 };
  const n = v.length;
  const median = n % 2 ? v[(n - 1) / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
  return { min: v[0], median, max: v[n - 1] };
}
const cpuMs = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1000; };
// CPU time per stage from the progress calls, as in bench_pipeline.cpp: a call
// with fraction 0 starts a stage, any other ends a piece of its work.
const CPU_STAGES = ['load', 'clean', 'curvature', 'cross_field', 'param+tracing', 'elimination',
  'extraction', 'metrics'];
function stageCpuProbe() {
  const probe = { ms: {}, current: 'load', last: cpuMs() };
  probe.fn = (stage, fraction) => {
    const now = cpuMs();
    const key = fraction <= 0 && stage !== probe.current ? probe.current : stage;
    probe.ms[key] = (probe.ms[key] ?? 0) + now - probe.last;
    probe.current = stage;
    probe.last = now;
    return true;
  };
  return probe;
}
const f = (x, d = 0) => (x < 10 && d === 0 ? x.toFixed(1) : x.toFixed(d));

if (!wasmAvailable()) {
  console.error(`wasm_bench: no module in ${wasmDir} (run scripts/build_wasm.sh)`);
  process.exit(1);
}
const modelsDir = process.env.AQ_SHARED_MODELS || path.resolve(repoRoot, '..', 'shared', 'models');
if (!fs.existsSync(modelsDir)) {
  console.error(`wasm_bench: ${modelsDir} absent, nothing to do`);
  process.exit(0);
}
const wanted = args.models === 'all' ? null : new Set(args.models.split(','));
const models = fs.readdirSync(modelsDir).filter((n) => n.endsWith('.obj'))
  .filter((n) => !wanted || wanted.has(n.replace(/\.obj$/, ''))).sort();
const modes = args.uniform ? ['anisotropic', 'uniform'] : ['anisotropic'];

const results = [];
for (const mode of modes) {
  for (const file of models) {
    const name = file.replace(/\.obj$/, '');
    const bytes = fs.readFileSync(path.join(modelsDir, file));
    // A fresh module per model: its heap size is then this model's high-water mark.
    const remesher = await createRemesher();
    const stages = Object.fromEntries(STAGES.map((s) => [s, []]));
    const wall = [], cpu = [];
    const stageCpu = Object.fromEntries(CPU_STAGES.map((s) => [s, []]));
    let stats = null;
    try {
      for (let r = 0; r < args.runs; ++r) {
        const probe = stageCpuProbe();
        remesher.onProgress(probe.fn);
        const c0 = cpuMs(), t0 = performance.now();
        probe.last = c0;
        remesher.load(new Uint8Array(bytes), file);
        stats = remesher.remesh({ targetVertices: args.target, mode });
        wall.push(performance.now() - t0);
        cpu.push(cpuMs() - c0);
        remesher.onProgress(null);
        for (const s of STAGES) stages[s].push(stats.timings_ms[s] ?? 0);
        probe.ms['param+tracing'] = (probe.ms.parameterization ?? 0) + (probe.ms.tracing ?? 0);
        for (const s of CPU_STAGES) stageCpu[s].push(probe.ms[s] ?? 0);
        console.error(`  ${name} ${mode} run ${r + 1}/${args.runs}: ${wall.at(-1).toFixed(0)} ms wall, ` +
          `${cpu.at(-1).toFixed(0)} ms CPU`);
      }
    } catch (e) {
      console.error(`wasm_bench: ${name} ${mode}: ${e.message}`);
      remesher.delete();
      continue;
    }
    const retarget = [];
    if (mode === 'anisotropic') {
      for (const t of [1000, 3000]) {
        const ms = [], metrics = [];
        let vertices = 0;
        for (let r = 0; r < 5; ++r) {
          remesher.retarget(t === 1000 ? 3000 : 1000);
          const s = remesher.retarget(t);
          ms.push(s.timings_ms.retarget);
          metrics.push(s.timings_ms.metrics);
          vertices = s.output.vertices;
        }
        retarget.push({ target: t, ms: summary(ms), metrics_ms: summary(metrics), vertices });
      }
    }
    results.push({
      name, mode, runs: args.runs, target: args.target,
      input: { vertices: stats.input.vertices, triangles: stats.input.faces },
      output: stats.output, error: stats.error,
      stages_ms: Object.fromEntries(STAGES.map((s) => [s, summary(stages[s])])),
      stages_cpu_ms: Object.fromEntries(CPU_STAGES.map((s) => [s, summary(stageCpu[s])])),
      wall_ms: summary(wall), cpu_ms: summary(cpu),
      heap_mb: remesher.stats().peak_memory_mb, retarget,
    });
    remesher.delete();
  }
}

// Native reference: bench_pipeline --json ({inputs: [...]}) or one CLI --stats object.
let native = [];
if (args.native) {
  const j = JSON.parse(fs.readFileSync(args.native, 'utf8'));
  if (Array.isArray(j.inputs)) native = j.inputs;
  else if (j.timings_ms) {
    native = [{ name: path.basename(args.native).replace(/\.(stats\.)?json$/, ''), mode: j.mode,
      stages_ms: Object.fromEntries(STAGES.map((s) => [s, { median: j.timings_ms[s] ?? 0 }])) }];
  }
}

let md = '### WASM (node) per-stage wall time, median of the runs (ms)\n\n' +
  '| model | triangles | mode | runs | ' + STAGES.map((s) => s.replace('_', ' ')).join(' | ') +
  ' | CPU ms | heap MB | out vertices | quads % | RMS | retarget(1000) ms | retarget(3000) ms |\n' +
  '|' + '---|'.repeat(STAGES.length + 11) + '\n';
for (const r of results) {
  const q = r.output.faces ? (100 * r.output.quads / r.output.faces).toFixed(1) : '0';
  const rt = (t) => { const x = r.retarget.find((e) => e.target === t); return x ? x.ms.median.toFixed(1) : ''; };
  md += `| ${r.name} | ${r.input.triangles} | ${r.mode} | ${r.runs} | ` +
    STAGES.map((s) => f(r.stages_ms[s].median)).join(' | ') +
    ` | ${r.cpu_ms.median.toFixed(0)} | ${r.heap_mb.toFixed(0)} | ${r.output.vertices} | ${q} | ` +
    `${r.error.rms.toFixed(5)} | ${rt(1000)} | ${rt(3000)} |\n`;
}
const paired = results.map((r) => [r, native.find((n) => n.name === r.name && (n.mode ?? 'anisotropic') === r.mode)])
  .filter(([, n]) => n);
if (paired.length) {
  md += '\n### WASM / native time ratio per stage (medians; stages under 5 ms native are noisy)\n\n' +
    '| model | mode | ' + STAGES.map((s) => s.replace('_', ' ')).join(' | ') + ' | CPU |\n' +
    '|' + '---|'.repeat(STAGES.length + 3) + '\n';
  for (const [r, n] of paired) {
    const ratio = (a, b) => (b > 0 ? (a / b).toFixed(2) : '');
    md += `| ${r.name} | ${r.mode} | ` +
      STAGES.map((s) => ratio(r.stages_ms[s].median, n.stages_ms[s]?.median ?? 0)).join(' | ') +
      ` | ${n.cpu_ms ? ratio(r.cpu_ms.median, n.cpu_ms.median) : ''} |\n`;
  }
}
md += '\n### WASM (node) per-stage CPU time, median of the runs (ms)\n\n' +
  '| model | mode | ' + CPU_STAGES.map((s) => s.replace('_', ' ')).join(' | ') + ' |\n' +
  '|' + '---|'.repeat(CPU_STAGES.length + 2) + '\n';
for (const r of results)
  md += `| ${r.name} | ${r.mode} | ` + CPU_STAGES.map((s) => f(r.stages_cpu_ms[s].median)).join(' | ') + ' |\n';
const pairedCpu = paired.filter(([, n]) => n.stages_cpu_ms);
if (pairedCpu.length) {
  md += '\n### WASM / native CPU-time ratio per stage (medians; far less sensitive to machine load ' +
    'than wall time; stages under 5 ms are noisy)\n\n' +
    '| model | mode | ' + CPU_STAGES.map((s) => s.replace('_', ' ')).join(' | ') + ' | whole run |\n' +
    '|' + '---|'.repeat(CPU_STAGES.length + 3) + '\n';
  for (const [r, n] of pairedCpu) {
    const ratio = (a, b) => (b > 0 ? (a / b).toFixed(2) : '');
    md += `| ${r.name} | ${r.mode} | ` +
      CPU_STAGES.map((s) => ratio(r.stages_cpu_ms[s].median, n.stages_cpu_ms[s]?.median ?? 0)).join(' | ') +
      ` | ${ratio(r.cpu_ms.median, n.cpu_ms.median)} |\n`;
  }
}
process.stdout.write(md);
if (args.json) fs.writeFileSync(args.json, JSON.stringify({ runs: args.runs, target: args.target, inputs: results }, null, 2) + '\n');
if (args.md) fs.writeFileSync(args.md, md);
