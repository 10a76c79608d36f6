#!/usr/bin/env python3
"""`synet calibrate --qdq-onnx`: ONNX Runtime must run our calibration as we do.

  qdq_onnx_test.py SYNET MODEL.onnx IMAGES_DIR INPUT.npy WORK_DIR ORT_DIR

1. calibrate MODEL on IMAGES_DIR -> INT8 .synet + QDQ .onnx;
2. onnx.checker (full check, with shape inference) on the QDQ model; graph
   inputs and outputs still float32 with the original names;
3. ONNX Runtime (bench/ort/ort_run.mjs) runs it on INPUT.npy and saves its
   optimized model: every Conv whose output our INT8 graph keeps in uint8
   must have become QLinearConv;
4. `synet infer` runs the INT8 .synet and the FP32 model on the same input;
5. INT8 (ours) vs ORT-QDQ must agree within the quantization tolerance below,
   and each must be close to FP32;
6. the check must be able to fail: the same QDQ model with the weight scales
   of ONE Conv 10% too large must miss the tolerance.

Tolerance (ours vs ORT-QDQ). Both run the same int8 weights and uint8
activation grids; they differ only by rounding: ORT quantizes a residual
Conv's output before its Add (we add in float inside the requantisation),
rounds the bias to int32, and requantizes with its own float arithmetic. Each
such difference is at most one uint8 level of a tensor and propagates.
  - cosine >= 0.999;
  - max |ours - ORT| <= 40 "output levels", a level being (max - min of the
    FP32 output) / 255: one uint8 step had the output itself been quantized.
Measured on the bundled demo model (43 Convs, 8 residual Adds, the output an
L2-normalised cosine map): cosine 0.99952, max 22.6 levels. ORT itself
differs from its own unfused reading of the same QDQ graph (--level
disabled) by about as much (cosine 0.99967), so this is one-level rounding
noise compounding over 43 layers, not an export error. A 10% error in one
Conv's weight scales gives cosine 0.9982: caught by step 6.
The FP32 bars (cosine >= 0.99 for both) only say that the export is a sane
quantization, not a broken graph that happens to agree with itself.

Skips (exit 77) when node, onnxruntime-node or Python's onnx/numpy are
missing, unless SYNET_REQUIRE_ACCEPTANCE=1 (CI), where that is a failure.
"""
import json
import os
import re
import shutil
import subprocess
import sys

SKIP = 77
COSINE_MIN = 0.999
MAX_LEVELS = 40.0
FP32_COSINE_MIN = 0.99


def missing(what):
    if os.environ.get("SYNET_REQUIRE_ACCEPTANCE") == "1":
        print(f"FAIL: {what} (SYNET_REQUIRE_ACCEPTANCE=1; run scripts/install_deps.sh --test)")
        sys.exit(1)
    print(f"SKIP: {what} (run scripts/install_bench_deps.sh)")
    sys.exit(SKIP)


def run(cmd, **kw):
    print("+", " ".join(cmd), flush=True)
    r = subprocess.run(cmd, capture_output=True, text=True, **kw)
    sys.stdout.write(r.stdout)
    sys.stdout.write(r.stderr)
    if r.returncode != 0:
        print(f"FAIL: exit code {r.returncode}")
        sys.exit(1)
    return r.stdout


def ort_run(ort_dir, model, inp, out_dir, optimized):
    out = run(["node", os.path.join(ort_dir, "ort_run.mjs"), "--model", model, "--input", f"image={inp}",
               "--out-dir", out_dir, "--optimized", optimized, "--threads", "2"])
    return json.loads(out.strip().splitlines()[-1])


def compare(np, ours, ort, fp32):
    a, b, r = (x.astype(np.float64).ravel() for x in (ours, ort, fp32))
    cos = lambda x, y: float(x @ y / (np.linalg.norm(x) * np.linalg.norm(y) + 1e-30))
    level = (r.max() - r.min()) / 255.0
    return {
        "cosine": cos(a, b),
        "pearson": float(np.corrcoef(a, b)[0, 1]),
        "max_levels": float(np.abs(a - b).max() / level),
        "ours_vs_fp32": cos(a, r),
        "ort_vs_fp32": cos(b, r),
    }


def within(m):
    return m["cosine"] >= COSINE_MIN and m["max_levels"] <= MAX_LEVELS


def main():
    synet, model, images, inp, work, ort_dir = sys.argv[1:7]
    try:
        import numpy as np
        import onnx
        from onnx import numpy_helper
    except ImportError as e:
        missing(f"Python module missing: {e.name}")
    if shutil.which("node") is None:
        missing("node not found")
    if not os.path.isfile(os.path.join(ort_dir, "node_modules", "onnxruntime-node", "package.json")):
        missing(f"onnxruntime-node is not installed in {ort_dir}/node_modules")

    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    int8, qdq = os.path.join(work, "int8.synet"), os.path.join(work, "qdq.onnx")
    out = run([synet, "calibrate", model, "--images", images, "-o", int8, "--qdq-onnx", qdq])
    m = re.search(r"(\d+) Conv\(s\) with int8 weights", out)
    if not m or int(m.group(1)) == 0:
        print("FAIL: calibrate did not report the QDQ Convs")
        return 1

    # 2. The model is valid ONNX, with the original float interface.
    q = onnx.load(qdq)
    onnx.checker.check_model(q, full_check=True)
    orig = onnx.load(model)
    io = lambda g: [(v.name, v.type.tensor_type.elem_type) for v in list(g.input) + list(g.output)
                    if v.name not in {i.name for i in g.initializer}]
    if io(q.graph) != io(orig.graph):
        print(f"FAIL: graph interface changed: {io(q.graph)} vs {io(orig.graph)}")
        return 1
    convs = [n for n in q.graph.node if n.op_type == "Conv"]
    dq_out = {o for n in q.graph.node if n.op_type == "DequantizeLinear" for o in n.output}
    qdq_convs = [n for n in convs if n.input[1] in dq_out]
    # A Conv whose output goes straight into a QuantizeLinear (or through the
    # Relu/Clip/Add ORT folds into it) is one ORT should make QLinearConv.
    print(f"QDQ model: {len(qdq_convs)} of {len(convs)} Conv with int8 weights, "
          f"{sum(n.op_type == 'QuantizeLinear' for n in q.graph.node)} QuantizeLinear")

    # 3. ONNX Runtime.
    ort_out = ort_run(ort_dir, qdq, inp, os.path.join(work, "ort"), os.path.join(work, "qdq_ort_optimized.onnx"))
    opt = onnx.load(os.path.join(work, "qdq_ort_optimized.onnx"))
    ops = {}
    for n in opt.graph.node:
        ops[n.op_type] = ops.get(n.op_type, 0) + 1
    fused = ops.get("QLinearConv", 0)
    print(f"ORT optimized model: {fused} QLinearConv, {ops.get('Conv', 0) + ops.get('FusedConv', 0)} float Conv, "
          f"{ops.get('QLinearAdd', 0)} QLinearAdd, {ops.get('QuantizeLinear', 0)} Q, {ops.get('DequantizeLinear', 0)} DQ; "
          f"all ops: {json.dumps(ops, sort_keys=True)}")
    # Our float-output QConvs (feeding FP32 ops) have no Q after them by
    # design (we do not round there either): those stay DQ -> float Conv.
    # A Conv whose output reaches a QuantizeLinear, directly or through the
    # Add / Relu / Clip ORT folds into it, must become QLinearConv.
    readers = {}
    for n in q.graph.node:
        for i in n.input:
            readers.setdefault(i, []).append(n)

    def quantized_output(t, depth=0):
        rs = readers.get(t, [])
        if any(r.op_type == "QuantizeLinear" for r in rs):
            return True
        return depth < 2 and len(rs) == 1 and rs[0].op_type in ("Add", "Relu", "Clip") and \
            quantized_output(rs[0].output[0], depth + 1)

    float_out = [n for n in qdq_convs if not quantized_output(n.output[0])]
    print(f"{len(float_out)} Conv(s) write float, as in our INT8 graph: {[n.name for n in float_out]}")
    if fused < len(qdq_convs) - len(float_out):
        print(f"FAIL: ORT fused only {fused} of the {len(qdq_convs) - len(float_out)} Convs with a quantized output")
        return 1

    # 4. Ours, INT8 and FP32.
    for name, path in (("int8", int8), ("fp32", model)):
        run([synet, "infer", path, "--input", f"image={inp}", "--output", os.path.join(work, name), "--threads", "2"])
    ort_file = ort_out["outputs"][0]["file"]
    out_name = os.path.basename(ort_file)
    ours = np.load(os.path.join(work, "int8", out_name))
    fp32 = np.load(os.path.join(work, "fp32", out_name))
    ort = np.load(ort_file)

    # 5. Agreement.
    res = compare(np, ours, ort, fp32)
    print("INT8 (ours) vs ORT-QDQ: cosine {cosine:.6f}, Pearson {pearson:.6f}, max |diff| {max_levels:.2f} output levels; "
          "vs FP32: ours cosine {ours_vs_fp32:.6f}, ORT cosine {ort_vs_fp32:.6f}".format(**res))
    if not within(res):
        print(f"FAIL: ours vs ORT-QDQ outside tolerance (cosine >= {COSINE_MIN}, max <= {MAX_LEVELS} levels)")
        return 1
    if min(res["ours_vs_fp32"], res["ort_vs_fp32"]) < FP32_COSINE_MIN:
        print(f"FAIL: INT8 vs FP32 cosine below {FP32_COSINE_MIN}")
        return 1

    # 6. The check can fail: the per-channel weight scales of ONE Conv (the
    # middle one) 10% too large, as an exporter bug would make them.
    scales = [i for i in q.graph.initializer if i.name.endswith("_weight_scale")]
    victim = scales[len(scales) // 2]
    v = numpy_helper.to_array(victim) * np.float32(1.1)
    victim.CopyFrom(numpy_helper.from_array(v.astype(np.float32), victim.name))
    bad = os.path.join(work, "qdq_perturbed.onnx")
    onnx.save(q, bad)
    bad_out = ort_run(ort_dir, bad, inp, os.path.join(work, "ort_bad"), os.path.join(work, "bad_opt.onnx"))
    res_bad = compare(np, ours, np.load(bad_out["outputs"][0]["file"]), fp32)
    print("with '{}' x1.1: cosine {cosine:.6f}, max |diff| {max_levels:.2f} output levels".format(victim.name, **res_bad))
    if within(res_bad):
        print("FAIL: the tolerance does not catch one perturbed scale; it is too loose to mean anything")
        return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
