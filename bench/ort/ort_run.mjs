// Runs an ONNX model once in ONNX Runtime (CPU) and writes every output as
// .npy, for tests that compare ORT's answer with ours (the QDQ export test).
//
//   node ort_run.mjs --model M.onnx --input NAME=FILE.npy... --out-dir DIR
//                    [--optimized OPT.onnx] [--threads T] [--level disabled|basic|extended|all]
//
// Session options are ort_bench.mjs's (all graph optimizations), so what is
// checked is what is timed (--level disabled: ORT's plain reading of the
// graph, e.g. QDQ as float ops, to tell a fusion difference from an export one). --optimized saves the model as ORT optimized it
// (optimizedModelFilePath), so a test can see which nodes it fused (e.g. how
// many Conv became QLinearConv). Outputs: DIR/<output name>.npy, with any
// character outside [A-Za-z0-9._-] replaced by '_'. Prints one JSON line:
// {"ok":true,"outputs":[{"name":...,"file":...,"dims":[...]}]} or {"error":...}.
import { mkdirSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { readNpy, writeNpy } from './npy.mjs';

function fail(msg) {
  process.stdout.write(JSON.stringify({ error: String(msg) }) + '\n');
  process.exit(1);
}

function parseArgs(argv) {
  const a = { model: '', outDir: '', optimized: '', threads: 1, level: 'all', inputs: [] };
  for (let i = 0; i < argv.length; ++i) {
    const k = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) fail(`option ${k} needs a value`);
      return argv[++i];
    };
    if (k === '--model') a.model = val();
    else if (k === '--out-dir') a.outDir = val();
    else if (k === '--optimized') a.optimized = val();
    else if (k === '--threads') a.threads = Number.parseInt(val(), 10);
    else if (k === '--level') a.level = val();
    else if (k === '--input') a.inputs.push(val());
    else fail(`unknown option '${k}'`);
  }
  if (!a.model || !a.outDir) fail('need --model FILE.onnx and --out-dir DIR');
  if (!Number.isInteger(a.threads) || a.threads < 1) fail('--threads needs a positive integer');
  if (!['disabled', 'basic', 'extended', 'all'].includes(a.level)) fail(`--level: unknown level '${a.level}'`);
  return a;
}

async function main() {
  const args = parseArgs(process.argv.slice(2));
  let ort;
  try {
    ort = (await import('onnxruntime-node')).default ?? (await import('onnxruntime-node'));
  } catch (e) {
    fail(`cannot load onnxruntime-node (run scripts/install_bench_deps.sh): ${e.message}`);
  }
  const options = {
    executionProviders: ['cpu'],
    intraOpNumThreads: args.threads,
    interOpNumThreads: 1,
    executionMode: 'sequential',
    graphOptimizationLevel: args.level,
  };
  if (args.optimized) {
    mkdirSync(dirname(args.optimized), { recursive: true });  // ORT does not create it
    options.optimizedModelFilePath = args.optimized;
  }
  let session;
  try {
    session = await ort.InferenceSession.create(args.model, options);
  } catch (e) {
    fail(`cannot load '${args.model}': ${e.message}`);
  }
  const feeds = {};
  for (const spec of args.inputs) {
    const eq = spec.indexOf('=');
    const name = eq >= 0 ? spec.slice(0, eq) : session.inputNames[0];
    if (!session.inputNames.includes(name)) fail(`model has no input '${name}' (inputs: ${session.inputNames.join(', ')})`);
    try {
      const v = readNpy(eq >= 0 ? spec.slice(eq + 1) : spec);
      feeds[name] = new ort.Tensor(v.type, v.data, v.dims);
    } catch (e) {
      fail(e.message);
    }
  }
  for (const name of session.inputNames) if (!feeds[name]) fail(`no --input for '${name}'`);
  let results;
  try {
    results = await session.run(feeds);
  } catch (e) {
    fail(`run failed: ${e.message}`);
  }
  mkdirSync(args.outDir, { recursive: true });
  const outputs = [];
  for (const name of session.outputNames) {
    const t = results[name];
    const file = join(args.outDir, name.replace(/[^A-Za-z0-9._-]/g, '_') + '.npy');
    try {
      writeNpy(file, { type: t.type, dims: t.dims, data: t.data });
    } catch (e) {
      fail(e.message);
    }
    outputs.push({ name, file, dims: t.dims });
  }
  process.stdout.write(JSON.stringify({ ok: true, outputs }) + '\n');
}

main().catch((e) => fail(e?.stack ?? e));
