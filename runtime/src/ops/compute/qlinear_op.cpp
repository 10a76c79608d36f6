// QLinear (SyNeT): INT8 linear layer over the last axis, the requantisation
// of kernels/ref/qgemm_ref.h fused into the GEMM epilogue.
//   Y[.., f] = requant( sum_k (X[.., k] - x_zero_point) * W[f][k] )
//   inputs:  0 X uint8 [.., K] (every leading axis is a token axis);
//            1 W int8 [F, K] (constant; [out, in], as Gemm with transB = 1);
//            2 scale float [F] (constant): w_scale[f] * x_scale / y_scale for a
//              uint8 output, w_scale[f] * x_scale for a float output;
//            3 B float [F] (optional constant): fp32 bias / y_scale (uint8
//              output) or the fp32 bias (float output);
//            4 residual uint8 (optional; the output's shape; uint8 output only)
//   attributes: x_zero_point; output = "uint8" (default) with y_zero_point,
//            y_min, y_max, residual_zero_point, residual_scale (its scale /
//            y_scale); or output = "float32" with relu (0/1): the edge of an
//            FP32 island, dequantised in the epilogue.
// The same attribute contract as QConv (qconv_op.cpp), so the calibrator
// writes both the same way; kernels/common/qlinear.h runs it.
#include <cmath>
#include <string>
#include <utility>

#include "common/qlinear.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/qepilogue_spec.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

// |acc| <= 255 * 128 * K must stay below 2^31 (docs/int8-kernels.md).
constexpr int64_t kMaxK = 65000;

struct QLinearSpec : QEpilogueSpec {
  int64_t tokens = 0, features = 0, k = 0;
  Shape out;
};

Expected<QLinearSpec> parse_qlinear(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 5, 1, 1));
  SYNET_RETURN_IF_ERROR(check_quant_attrs(v, /*conv_window=*/false));
  SYNET_RETURN_IF_ERROR(check_quant_inputs(v));
  const Shape& xs = v.input(0)->shape;
  const Shape& ws = v.input(1)->shape;
  if (xs.rank < 1) return InvalidModel(cat(v.where(), "X must have rank >= 1, got ", xs.to_string()));
  if (ws.rank != 2) return InvalidModel(cat(v.where(), "W must be 2-D [features, K], got ", ws.to_string()));
  QLinearSpec s;
  s.k = xs[xs.rank - 1];
  s.features = ws[0];
  if (ws[1] != s.k)
    return InvalidModel(cat(v.where(), "W ", ws.to_string(), " has K = ", ws[1], " but X ", xs.to_string(), " has K = ",
                            s.k));
  if (s.k > kMaxK)
    return Unsupported(cat(v.where(), "K = ", s.k, " exceeds ", kMaxK, " (the int32 accumulator could overflow)"));
  s.out = xs;
  s.out[s.out.rank - 1] = s.features;
  SYNET_RETURN_IF_ERROR(check_shape(v, s.out, "output Y"));
  s.tokens = s.k > 0 ? xs.numel() / s.k : s.out.numel() / (s.features > 0 ? s.features : 1);
  SYNET_ASSIGN_OR_RETURN(static_cast<QEpilogueSpec&>(s), parse_requant(v, s.features, s.out));
  return s;
}

// Weights packed once here; run() only packs activation panels into the
// arena scratch, so nothing is allocated per run.
class QLinearKernel final : public Kernel {
 public:
  QLinearKernel(QLinearSpec s, const QgemmPlan& plan, QlinearWeights w)
      : s_(std::move(s)), plan_(plan), w_(std::move(w)), name_(std::string("qlinear__") + plan.uk.name) {}
  const char* name() const override { return name_.c_str(); }
  size_t scratch_bytes() const override { return qlinear_scratch_bytes(plan_); }
  Status run(const KernelArgs& a) override {
    QgemmEpilogue ep = s_.ep;
    ep.c = a.outputs[0].data;
    ep.ldc = s_.features;
    ep.scale = a.inputs[2].as<const float>();
    ep.bias = a.inputs.size() > 3 && a.inputs[3].present() ? a.inputs[3].as<const float>() : nullptr;
    if (a.inputs.size() > 4 && a.inputs[4].present()) {
      ep.residual = a.inputs[4].as<const uint8_t>();
      ep.ld_residual = s_.features;
    }
    qlinear_run(plan_, w_.view, a.inputs[0].as<const uint8_t>(), s_.k, ep, a.scratch, a.pool);
    return {};
  }

 private:
  QLinearSpec s_;
  QgemmPlan plan_;
  QlinearWeights w_;
  std::string name_;
};

}  // namespace

Status qlinear_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(QLinearSpec s, parse_qlinear(v));
  set_output(v, 0, s.float_out ? DType::kFloat32 : DType::kUint8, s.out);
  return {};
}

Expected<std::unique_ptr<Kernel>> qlinear_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(QLinearSpec s, parse_qlinear(v));
  // The same kernel set for every ISA level: kScalar gets the portable
  // reference micro-kernel, so the scalar path is the ground truth the
  // optimized ones must equal byte for byte.
  const QgemmPlan plan = qlinear_plan(config.isa, config.cpu, s.tokens, s.features, s.k, config.num_threads);
  QlinearWeights w = qlinear_pack_weights(plan, v.input(1)->as<int8_t>(), s.k, s.x_zp);
  return make_kernel<QLinearKernel>(std::move(s), plan, std::move(w));
}

uint64_t qlinear_macs(const NodeView& v) {
  const TensorInfo* x = v.input(0);
  if (x == nullptr || x->shape.rank < 1) return 0;
  return mul_macs({static_cast<int64_t>(output_numel_macs(v)), x->shape[x->shape.rank - 1]});
}

}  // namespace synet::compute
