// Per-node table of an ONNX Runtime profile (ort_bench.mjs --profile), to set
// beside `synet bench --profile` layer by layer:
//
//   node ort_profile_table.mjs PROFILE.json [--skip N] [--top K]
//
// Each node's time is the median over the runs after the first N (default 3:
// ort_bench's warm-up), from ORT's "<node>_kernel_time" events; rows slowest
// first: median ms, share of the sum, op type, node name (ORT names a fused
// node after its output). The last line gives the median of the whole runs.
import { readFileSync } from 'node:fs';

function fail(msg) {
  process.stderr.write(`ort_profile_table: ${msg}\n`);
  process.exit(1);
}

const argv = process.argv.slice(2);
let file = '';
let skip = 3;
let top = Infinity;
for (let i = 0; i < argv.length; ++i) {
  const k = argv[i];
  const num = () => {
    const v = Number.parseInt(argv[++i], 10);
    if (!Number.isInteger(v) || v < 0) fail(`${k} needs a non-negative integer`);
    return v;
  };
  if (k === '--skip') skip = num();
  else if (k === '--top') top = num();
  else if (!file) file = k;
  else fail(`unexpected argument '${k}'`);
}
if (!file) fail('usage: ort_profile_table.mjs PROFILE.json [--skip N] [--top K]');

let events;
try {
  events = JSON.parse(readFileSync(file, 'utf8'));
} catch (e) {
  fail(`cannot read '${file}': ${e.message}`);
}
if (!Array.isArray(events)) fail(`'${file}' is not an ONNX Runtime profile (expected a JSON array of events)`);

const median = (xs) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length % 2 ? s[(s.length - 1) / 2] : (s[s.length / 2 - 1] + s[s.length / 2]) / 2;
};

// Runs are counted by model_run events; a node's i-th event belongs to run i.
const runs = events.filter((e) => e.cat === 'Session' && e.name === 'model_run').map((e) => e.dur);
const nodes = new Map();
for (const e of events) {
  if (e.cat !== 'Node' || typeof e.name !== 'string' || !e.name.endsWith('_kernel_time')) continue;
  const name = e.name.slice(0, -'_kernel_time'.length);
  if (!nodes.has(name)) nodes.set(name, { op: e.args?.op_name ?? '?', dur: [] });
  nodes.get(name).dur.push(e.dur);
}
if (nodes.size === 0) fail(`'${file}' has no node timings (was it written with enableProfiling?)`);
if (runs.length <= skip) fail(`'${file}' holds ${runs.length} runs, not more than --skip ${skip}`);

const rows = [...nodes].map(([name, n]) => ({ name, op: n.op, ms: median(n.dur.slice(skip)) / 1000 }));
rows.sort((a, b) => b.ms - a.ms);
const sum = rows.reduce((s, r) => s + r.ms, 0);
console.log(`${'ms'.padStart(8)}  ${'share'.padStart(6)}  ${'op'.padEnd(18)} node`);
for (const r of rows.slice(0, top))
  console.log(`${r.ms.toFixed(3).padStart(8)}  ${((100 * r.ms) / sum).toFixed(1).padStart(5)}%  ${r.op.padEnd(18)} ${r.name}`);
console.log(`nodes ${rows.length}, sum of node medians ${sum.toFixed(3)} ms, median run ${(median(runs.slice(skip)) / 1000).toFixed(3)} ms over ${runs.length - skip} runs`);
