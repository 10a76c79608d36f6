#!/usr/bin/env python3
"""`synet calibrate --qdq-onnx`: ONNX Runtime must run our calibration as we do.

  qdq_onnx_test.py SYNET MODEL.onnx IMAGES_DIR INPUT WORK_DIR ORT_DIR
                   [--make-model SCRIPT] [--tolerance COSINE,LEVELS]

INPUT is an .npy, or a binary PPM frame preprocessed as MODEL's metadata says
(nearest-neighbour stretch, scale, mean, std). --make-model: MODEL is first
written into WORK_DIR by `python SCRIPT MODEL` (make_tiny_transformer.py).

1. calibrate MODEL on IMAGES_DIR -> INT8 .synet + QDQ .onnx; the QDQ model
   must have int8 weights on as many Convs and linear layers (MatMul / Gemm)
   as the INT8 .synet has QConvs and QLinears;
2. onnx.checker (full check, with shape inference) on the QDQ model; graph
   inputs and outputs still float32 with the original names; each linear
   layer's weight scales equal max|w|/127 per output feature of the original
   float weights, exactly (numpy float32), and its int8 weights round(w/s);
3. ONNX Runtime (bench/ort/ort_run.mjs) runs it on INPUT and saves its
   optimized model: every Conv whose output our INT8 graph keeps in uint8
   must have become QLinearConv, every linear layer with int8 weights a
   QGemm, QLinearMatMul or MatMulIntegerToFloat;
4. `synet infer` runs the INT8 .synet and the FP32 model on the same input;
5. INT8 (ours) vs ORT-QDQ must agree within the quantization tolerance below,
   and each must be close to FP32;
6. the check must be able to fail: the same QDQ model with the weight scales
   of ONE Conv (the middle one) 10% too large must miss the tolerance, and so
   must one with ONE linear layer's (the middle one) 10% too large.

Tolerance (ours vs ORT-QDQ). Both run the same int8 weights and uint8
activation grids; they differ only by rounding: ORT quantizes a residual
Conv's output before its Add (we add in float inside the requantisation),
rounds the bias to int32, and requantizes with its own float arithmetic. Each
such difference is at most one uint8 level of a tensor and propagates. A
"level" is (max - min of the FP32 output) / 255: one uint8 step had the
output itself been quantized.

Demo model (cli_calibrate_qdq_onnx, the defaults): cosine >= 0.999, max
|ours - ORT| <= 40 levels. Measured on the bundled demo model (43 Convs, 8
residual Adds, the output an L2-normalised cosine map): cosine 0.99952, max
22.6 levels. ORT itself differs from its own unfused reading of the same QDQ
graph (--level disabled) by about as much (cosine 0.99967), so this is
one-level rounding noise compounding over 43 layers, not an export error. A
10% error in one Conv's weight scales gives cosine 0.9982: caught by step 6.

Tiny ViT (cli_calibrate_qdq_onnx_linear, --tolerance 0.9998,2; 1 patch Conv,
8 MatMul + bias Add, 1 Gemm head, 10 logits; ORT 1.30 makes all 9 linear
layers QGemm writing float, as ours write float; the patch Conv writes float
in ours, so it stays DQ -> float Conv): cosine >= 0.9998, max <= 2 levels.
Measured on frame f0040: cosine 0.999990, max 0.64 levels (0.68 on f0005);
ours vs FP32 0.99996, ORT vs FP32 0.99998. A 10% error in one linear layer's
weight scales gives, layer by layer, cosine 0.99883 to 0.99983 and max 2.6 to
8.5 levels (the head Gemm: cosine 0.99999, as scaling all logits keeps their
direction, but 12.7 levels); the patch Conv's: cosine 0.99762, 8.1 levels.
2 levels is about 3x the measured disagreement and below the smallest
perturbation's 2.6; the middle linear layer that step 6 perturbs
(blocks.1/qkv) gives cosine 0.99941, 4.9 levels. The tolerance is tighter
than the demo model's because there are 10 layers, not 43, to compound over.

The FP32 bars (cosine >= 0.99 for both) only say that the export is a sane
quantization, not a broken graph that happens to agree with itself.

Skips (exit 77) when node, onnxruntime-node or Python's onnx/numpy are
missing, unless SYNET_REQUIRE_ACCEPTANCE=1 (CI), where that is a failure.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys

SKIP = 77
FP32_COSINE_MIN = 0.99
# ORT ops that run a QDQ linear layer on the int8 weights.
ORT_QUANTIZED_LINEAR = ("QGemm", "QLinearMatMul", "MatMulIntegerToFloat")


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


def read_ppm(np, path):
    with open(path, "rb") as f:
        data = f.read()
    magic, w, h, maxval, pixels = data.split(maxsplit=4)
    if magic != b"P6" or int(maxval) != 255:
        raise ValueError(f"{path}: not an 8-bit binary PPM")
    w, h = int(w), int(h)
    return np.frombuffer(pixels[:w * h * 3], np.uint8).reshape(h, w, 3)


def frame_input(np, onnx_model, ppm, out):
    """The frame as MODEL's input: the preprocessing its metadata states."""
    meta = {p.key: p.value for p in onnx_model.metadata_props}
    dims = [d.dim_value for d in onnx_model.graph.input[0].type.tensor_type.shape.dim]
    img = read_ppm(np, ppm).astype(np.float32)
    if meta.get("preprocess.channels", "RGB") == "BGR":
        img = img[..., ::-1]
    ys = np.arange(dims[2]) * img.shape[0] // dims[2]
    xs = np.arange(dims[3]) * img.shape[1] // dims[3]
    x = img[ys][:, xs] * np.float32(meta.get("preprocess.scale", "1"))
    vec = lambda key, v: np.array(meta.get(key, v).split(","), np.float32)
    x = (x - vec("preprocess.mean", "0,0,0")) / vec("preprocess.std", "1,1,1")
    np.save(out, np.ascontiguousarray(x.transpose(2, 0, 1)[None], dtype=np.float32))
    return out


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


def op_counts(graph):
    ops = {}
    for n in graph.node:
        ops[n.op_type] = ops.get(n.op_type, 0) + 1
    return ops


def attr(node, name, default):
    for a in node.attribute:
        if a.name == name:
            return a.i
    return default


def check_linear_weights(np, numpy_helper, q, orig, linears):
    """Step 2: our scales are max|w|/127 of the original float weights (what
    graph_quantizer computes), bit for bit, and the int8 weights round(w/s)."""
    init = {i.name: numpy_helper.to_array(i) for i in q.graph.initializer}
    orig_init = {i.name: numpy_helper.to_array(i) for i in orig.graph.initializer}
    orig_node = {n.name: n for n in orig.graph.node}
    dq_of = {n.output[0]: n for n in q.graph.node if n.op_type == "DequantizeLinear"}
    checked = 0
    for n in linears:
        w = orig_init.get(orig_node[n.name].input[1]) if n.name in orig_node else None
        if w is None:
            continue  # B computed in the original graph: nothing to compare with here
        dq = dq_of[n.input[1]]
        axis = attr(dq, "axis", 1)
        want_axis = 0 if n.op_type == "Gemm" and attr(n, "transB", 0) else 1
        wq, s = init[dq.input[0]], init[dq.input[1]]
        want_s = np.abs(w).max(axis=1 - want_axis).astype(np.float32) / np.float32(127)
        want_s[want_s == 0] = 1
        if axis != want_axis or wq.shape != w.shape or not np.array_equal(s, want_s):
            print(f"FAIL: {n.name}: weight DQ axis {axis} (want {want_axis}), shape {wq.shape} (want {w.shape}), "
                  f"scales equal to max|w|/127: {np.array_equal(s, want_s)}")
            return False
        s_b = np.expand_dims(s, 1 - axis)
        want_q = np.clip(np.rint(w / s_b), -127, 127).astype(np.int8)
        if not np.array_equal(wq, want_q):
            print(f"FAIL: {n.name}: int8 weights differ from round(w / scale) in "
                  f"{int((wq != want_q).sum())} of {wq.size}")
            return False
        checked += 1
    print(f"{checked} linear layer(s): weight scales and int8 weights as max|w|/127 of the original weights")
    return True


def perturbed(np, numpy_helper, onnx, q, scale, path):
    """The QDQ model with one weight-scale initializer 10% too large, as an
    exporter bug would make it."""
    bad = onnx.ModelProto()
    bad.CopyFrom(q)
    victim = next(i for i in bad.graph.initializer if i.name == scale)
    v = numpy_helper.to_array(victim) * np.float32(1.1)
    victim.CopyFrom(numpy_helper.from_array(v.astype(np.float32), victim.name))
    onnx.save(bad, path)
    return path


def main():
    ap = argparse.ArgumentParser()
    for a in ("synet", "model", "images", "input", "work", "ort_dir"):
        ap.add_argument(a)
    ap.add_argument("--make-model", default="")
    ap.add_argument("--tolerance", default="0.999,40", help="COSINE,LEVELS")
    args = ap.parse_args()
    cosine_min, max_levels = (float(v) for v in args.tolerance.split(","))
    synet, model, work, ort_dir = args.synet, args.model, args.work, args.ort_dir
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

    def within(m):
        return m["cosine"] >= cosine_min and m["max_levels"] <= max_levels

    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    if args.make_model:
        run([sys.executable, args.make_model, model])
    inp = args.input
    if not inp.endswith(".npy"):
        inp = frame_input(np, onnx.load(model), inp, os.path.join(work, "input.npy"))
    int8, qdq = os.path.join(work, "int8.synet"), os.path.join(work, "qdq.onnx")
    out = run([synet, "calibrate", model, "--images", args.images, "-o", int8, "--qdq-onnx", qdq])
    exported = re.search(r"(\d+) Conv\(s\) with int8 weights, (\d+) linear layer\(s\)", out)
    ours_conv = re.search(r"(\d+) of \d+ convolutions in INT8", out)
    ours_lin = re.search(r"and (\d+) of \d+ linear layers", out)
    if not (exported and ours_conv and ours_lin) or int(exported.group(1)) + int(exported.group(2)) == 0:
        print("FAIL: calibrate did not report the QDQ Convs and linear layers")
        return 1
    if (exported.group(1), exported.group(2)) != (ours_conv.group(1), ours_lin.group(1)):
        print(f"FAIL: QDQ model has {exported.group(1)} Conv(s) and {exported.group(2)} linear layer(s) with int8 "
              f"weights, our INT8 file {ours_conv.group(1)} and {ours_lin.group(1)}")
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
    dq_out = {o for n in q.graph.node if n.op_type == "DequantizeLinear" for o in n.output}
    convs = [n for n in q.graph.node if n.op_type == "Conv"]
    qdq_convs = [n for n in convs if n.input[1] in dq_out]
    linears = [n for n in q.graph.node if n.op_type in ("MatMul", "Gemm") and n.input[1] in dq_out]
    print(f"QDQ model: {len(qdq_convs)} of {len(convs)} Conv and {len(linears)} MatMul / Gemm with int8 weights, "
          f"{sum(n.op_type == 'QuantizeLinear' for n in q.graph.node)} QuantizeLinear")
    if len(qdq_convs) != int(exported.group(1)) or len(linears) != int(exported.group(2)):
        print("FAIL: the QDQ model's int8-weight layers differ from what calibrate reported")
        return 1
    if not check_linear_weights(np, numpy_helper, q, orig, linears):
        return 1

    # 3. ONNX Runtime.
    ort_out = ort_run(ort_dir, qdq, inp, os.path.join(work, "ort"), os.path.join(work, "qdq_ort_optimized.onnx"))
    ops = op_counts(onnx.load(os.path.join(work, "qdq_ort_optimized.onnx")).graph)
    fused = ops.get("QLinearConv", 0)
    fused_linear = sum(ops.get(o, 0) for o in ORT_QUANTIZED_LINEAR)
    print(f"ORT optimized model: {fused} QLinearConv, {ops.get('Conv', 0) + ops.get('FusedConv', 0)} float Conv, "
          f"{ops.get('QLinearAdd', 0)} QLinearAdd, "
          + ", ".join(f"{ops.get(o, 0)} {o}" for o in ORT_QUANTIZED_LINEAR)
          + f", {ops.get('QuantizeLinear', 0)} Q, {ops.get('DequantizeLinear', 0)} DQ; "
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
    # A linear layer fuses with a float output too (the int32 bias makes
    # that possible): all of them, or ORT ran some in float.
    if fused_linear < len(linears):
        print(f"FAIL: ORT fused only {fused_linear} of the {len(linears)} linear layers with int8 weights")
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
        print(f"FAIL: ours vs ORT-QDQ outside tolerance (cosine >= {cosine_min}, max <= {max_levels} levels)")
        return 1
    if min(res["ours_vs_fp32"], res["ort_vs_fp32"]) < FP32_COSINE_MIN:
        print(f"FAIL: INT8 vs FP32 cosine below {FP32_COSINE_MIN}")
        return 1

    # 6. The check can fail: the weight scales of the middle Conv, then of
    # the middle linear layer, 10% too large.
    dq_scale = {n.output[0]: n.input[1] for n in q.graph.node if n.op_type == "DequantizeLinear"}
    victims = [dq_scale[layers[len(layers) // 2].input[1]] for layers in (qdq_convs, linears) if layers]
    for k, victim in enumerate(victims):
        bad = perturbed(np, numpy_helper, onnx, q, victim, os.path.join(work, f"qdq_perturbed_{k}.onnx"))
        bad_out = ort_run(ort_dir, bad, inp, os.path.join(work, f"ort_bad_{k}"), os.path.join(work, f"bad_opt_{k}.onnx"))
        res_bad = compare(np, ours, np.load(bad_out["outputs"][0]["file"]), fp32)
        print("with '{}' x1.1: cosine {cosine:.6f}, max |diff| {max_levels:.2f} output levels".format(victim, **res_bad))
        if within(res_bad):
            print("FAIL: the tolerance does not catch one perturbed scale; it is too loose to mean anything")
            return 1
    print("PASS")
    return 0


if __name__ == "__main__":
    sys.exit(main())
