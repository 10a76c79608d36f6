// LayerNormalization (opset 17): normalizes over axes [axis, rank).
#include <cmath>

#include <string>

#include "common/vecops_run.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/layernorm_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

// Scale/B must hold exactly the normalized block: its trailing dims (leading 1s allowed).
Status check_param(const NodeView& v, size_t i, const char* what, const Shape& x, int axis) {
  const Shape& s = v.input(i)->shape;
  int64_t norm = 1;
  for (int d = axis; d < x.rank; ++d) norm *= x[d];
  bool ok = s.numel() == norm && s.rank <= x.rank;
  for (int d = 0; ok && d < s.rank; ++d) {
    const int xd = x.rank - s.rank + d;
    ok = xd >= axis ? s[d] == x[xd] : s[d] == 1;
  }
  if (!ok)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") has shape ", s.to_string(),
                            "; it must match the normalized dims of X ", x.to_string(), " from axis ", axis));
  return {};
}

Expected<LayerNormParams> parse_layernorm(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 3, 1, 3));
  SYNET_RETURN_IF_ERROR(check_attrs(
      v, {{"axis", AttrType::kInt}, {"epsilon", AttrType::kFloat}, {"stash_type", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(reject_extra_outputs(v, 1, "Mean / InvStdDev"));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
  SYNET_RETURN_IF_ERROR(require_float(v, 1, "Scale"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 2, "B"));
  const int64_t stash = v.node.attr_int("stash_type", 1);
  if (stash != 1)
    return Unsupported(cat(v.where(), "attribute 'stash_type' = ", stash, " is not supported (only 1 = float32)"));
  const Shape& x = v.input(0)->shape;
  if (x.rank == 0) return InvalidModel(cat(v.where(), "input X must have rank >= 1, got a scalar"));
  SYNET_ASSIGN_OR_RETURN(int axis, normalize_axis(v, v.node.attr_int("axis", -1), x.rank, "attribute 'axis'"));
  SYNET_RETURN_IF_ERROR(check_param(v, 1, "Scale", x, axis));
  if (v.input(2)) SYNET_RETURN_IF_ERROR(check_param(v, 2, "B", x, axis));
  LayerNormParams p;
  p.epsilon = v.node.attr_float("epsilon", 1e-5f);
  if (!(p.epsilon >= 0.f) || std::isinf(p.epsilon))
    return InvalidModel(cat(v.where(), "attribute 'epsilon' = ", p.epsilon, " must be a finite value >= 0"));
  p.rows = 1;
  for (int d = 0; d < axis; ++d) p.rows *= x[d];
  p.norm = 1;
  for (int d = axis; d < x.rank; ++d) p.norm *= x[d];
  return p;
}

// vec == nullptr (kScalar) runs the reference kernel.
class LayerNormKernel final : public Kernel {
 public:
  LayerNormKernel(const LayerNormParams& p, const VecOps* vec)
      : p_(p), vec_(vec), name_(vec ? std::string("layernorm_f32__") + vec->isa : "layernorm_f32_ref") {}
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    if (vec_ != nullptr)
      layernorm_f32_vec(*vec_, p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), bias,
                        a.outputs[0].as<float>(), a.pool);
    else
      layernorm_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), bias,
                        a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  LayerNormParams p_;
  const VecOps* vec_;
  std::string name_;
};

}  // namespace

Status layernorm_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(parse_layernorm(v).status());
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

Expected<std::unique_ptr<Kernel>> layernorm_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(LayerNormParams p, parse_layernorm(v));
  return make_kernel<LayerNormKernel>(p, vec_ops(config.isa));
}

uint64_t layernorm_macs(const NodeView& v) { return mul_macs({static_cast<int64_t>(output_numel_macs(v)), 2}); }

}  // namespace synet::compute
