// Runs an ONNX model in ONNX Runtime (CPU) and prints its latencies as JSON,
// for `synet bench --compare` (which drives it) or by hand.
//
//   node ort_bench.mjs --model M.onnx [--threads T] [--input NAME=FILE.npy]...
//                      [--warmup W] [--runs N] [--serve] [--profile PREFIX]
//
// Session: CPU provider, intra_op_num_threads = T, inter_op 1, sequential,
// all graph optimizations: ORT at its best on T threads, the same budget
// synet gets. Inputs come from .npy files (float32/int64/int32/uint8/int8/
// bool) or are zeros when a static shape is known.
//
// Output, one JSON object per line:
//   {"ready":true,"ort_version":...,"load_ms":...,"inputs":[...]}   after load + warm-up
//   default:  {"run":i,"ms":x} per timed run, then {"done":true}
//   --serve:  reads "run K" lines on stdin and answers {"ms":[...]} per line,
//             so the caller can interleave blocks of runs with other frameworks;
//             "quit" or end of input exits.
//   --profile: ORT's own per-node profile of the warm-up and timed runs is
//             written to PREFIX_<date>.json, and {"profile":"FILE"} printed
//             before {"done":true}; ort_profile_table.mjs summarises it. (Its
//             timer adds ~5 % to every node, so read the latencies without it.)
//   any failure: {"error":"..."} and exit code 1.
import { readdirSync, statSync } from 'node:fs';
import { basename, dirname, join } from 'node:path';
import { createInterface } from 'node:readline';
import { readNpy } from './npy.mjs';

function fail(msg) {
  process.stdout.write(JSON.stringify({ error: String(msg) }) + '\n');
  process.exit(1);
}

function parseArgs(argv) {
  const a = { model: '', threads: 1, warmup: 3, runs: 20, serve: false, profile: '', inputs: [] };
  for (let i = 0; i < argv.length; ++i) {
    const k = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) fail(`option ${k} needs a value`);
      return argv[++i];
    };
    if (k === '--model') a.model = val();
    else if (k === '--threads') a.threads = Number.parseInt(val(), 10);
    else if (k === '--warmup') a.warmup = Number.parseInt(val(), 10);
    else if (k === '--runs') a.runs = Number.parseInt(val(), 10);
    else if (k === '--input') a.inputs.push(val());
    else if (k === '--serve') a.serve = true;
    else if (k === '--profile') a.profile = val();
    else fail(`unknown option '${k}'`);
  }
  if (!a.model) fail('need --model FILE.onnx');
  if (a.profile && a.serve) fail('--profile is for a plain run, not --serve');
  for (const [k, v] of [['--threads', a.threads], ['--warmup', a.warmup], ['--runs', a.runs]])
    if (!Number.isInteger(v) || v < (k === '--warmup' ? 0 : 1)) fail(`${k} needs a positive integer`);
  return a;
}

function newestProfile(prefix) {
  const dir = dirname(prefix) || '.';
  const base = basename(prefix) + '_';
  const found = readdirSync(dir)
    .filter((f) => f.startsWith(base) && f.endsWith('.json'))
    .map((f) => join(dir, f))
    .sort((x, y) => statSync(y).mtimeMs - statSync(x).mtimeMs);
  if (found.length === 0) fail(`ONNX Runtime wrote no profile ${prefix}_*.json`);
  return found[0];
}

const zeroArrays = {
  float32: Float32Array, float16: Uint16Array, int64: BigInt64Array, int32: Int32Array,
  uint8: Uint8Array, int8: Int8Array, bool: Uint8Array,
};

async function main() {
  const args = parseArgs(process.argv.slice(2));
  let ort;
  try {
    ort = (await import('onnxruntime-node')).default ?? (await import('onnxruntime-node'));
  } catch (e) {
    fail(`cannot load onnxruntime-node (run scripts/install_bench_deps.sh): ${e.message}`);
  }
  const t0 = process.hrtime.bigint();
  let session;
  try {
    session = await ort.InferenceSession.create(args.model, {
      executionProviders: ['cpu'],
      intraOpNumThreads: args.threads,
      interOpNumThreads: 1,
      executionMode: 'sequential',
      graphOptimizationLevel: 'all',
      ...(args.profile ? { enableProfiling: true, profileFilePrefix: args.profile } : {}),
    });
  } catch (e) {
    fail(`cannot load '${args.model}': ${e.message}`);
  }
  const loadMs = Number(process.hrtime.bigint() - t0) / 1e6;

  const given = new Map();
  for (const spec of args.inputs) {
    const eq = spec.indexOf('=');
    const name = eq >= 0 ? spec.slice(0, eq) : session.inputNames[0];
    const path = eq >= 0 ? spec.slice(eq + 1) : spec;
    if (!session.inputNames.includes(name)) fail(`model has no input '${name}' (inputs: ${session.inputNames.join(', ')})`);
    try {
      given.set(name, readNpy(path));
    } catch (e) {
      fail(e.message);
    }
  }
  const feeds = {};
  const described = [];
  session.inputNames.forEach((name, i) => {
    let v = given.get(name);
    if (!v) {
      const meta = session.inputMetadata?.[i];
      const dims = meta?.shape ?? [];
      if (!meta?.isTensor || dims.some((d) => typeof d !== 'number' || d < 0))
        fail(`input '${name}' has no static shape; pass --input ${name}=FILE.npy`);
      const Arr = zeroArrays[meta.type];
      if (!Arr) fail(`input '${name}': no zeros for type ${meta.type}; pass --input ${name}=FILE.npy`);
      v = { type: meta.type, dims, data: new Arr(dims.reduce((x, y) => x * y, 1)) };
    }
    feeds[name] = new ort.Tensor(v.type, v.data, v.dims);
    described.push({ name, type: v.type, dims: v.dims, from: given.has(name) ? 'npy' : 'zeros' });
  });

  const runOnce = async () => {
    const s = process.hrtime.bigint();
    await session.run(feeds);
    return Number(process.hrtime.bigint() - s) / 1e6;
  };
  try {
    for (let i = 0; i < args.warmup; ++i) await runOnce();
  } catch (e) {
    fail(`run failed: ${e.message}`);
  }
  process.stdout.write(JSON.stringify({ ready: true, ort_version: ort.env?.versions?.common ?? '1.30.0',
    load_ms: loadMs, threads: args.threads, inputs: described }) + '\n');

  if (!args.serve) {
    for (let i = 0; i < args.runs; ++i) process.stdout.write(JSON.stringify({ run: i, ms: await runOnce() }) + '\n');
    if (args.profile) {
      // endProfiling() returns the file name in recent versions; otherwise
      // it is the newest PREFIX_*.json.
      let file = session.endProfiling();
      if (typeof file !== 'string' || !file) file = newestProfile(args.profile);
      process.stdout.write(JSON.stringify({ profile: file }) + '\n');
    }
    process.stdout.write(JSON.stringify({ done: true }) + '\n');
    return;
  }
  const rl = createInterface({ input: process.stdin, terminal: false });
  for await (const line of rl) {
    const m = /^run\s+(\d+)\s*$/.exec(line);
    if (line.trim() === 'quit') break;
    if (!m) fail(`bad command '${line}' (expected 'run K' or 'quit')`);
    const ms = [];
    for (let i = 0; i < Number(m[1]); ++i) ms.push(await runOnce());
    process.stdout.write(JSON.stringify({ ms }) + '\n');
  }
}

main().catch((e) => fail(e?.stack ?? e));
