// Softmax, opset-13 semantics (one axis). Opset < 13 nodes carry
// legacy_axis_flatten = 1 (set by the importer): softmax over the flattened
// block [axis, rank), default axis 1.
#include <string>

#include "common/vecops_run.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/softmax_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

Expected<SoftmaxParams> parse_softmax(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}, {"legacy_axis_flatten", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "input"));
  const int64_t legacy = v.node.attr_int("legacy_axis_flatten", 0);
  if (legacy != 0 && legacy != 1)
    return InvalidModel(cat(v.where(), "attribute 'legacy_axis_flatten' = ", legacy, " must be 0 or 1"));
  const Shape& s = v.input(0)->shape;
  if (s.rank == 0) return InvalidModel(cat(v.where(), "input must have rank >= 1, got a scalar"));
  SYNET_ASSIGN_OR_RETURN(int axis, normalize_axis(v, v.node.attr_int("axis", legacy ? 1 : -1), s.rank, "attribute 'axis'"));
  SoftmaxParams p;
  p.outer = 1;
  for (int d = 0; d < axis; ++d) p.outer *= s[d];
  if (legacy) {
    p.dim = 1;
    for (int d = axis; d < s.rank; ++d) p.dim *= s[d];
    p.inner = 1;
  } else {
    p.dim = s[axis];
    p.inner = 1;
    for (int d = axis + 1; d < s.rank; ++d) p.inner *= s[d];
  }
  return p;
}

// vec == nullptr runs the reference kernel: kScalar, and softmax over an
// inner axis (inner > 1), which no model we run has.
class SoftmaxKernel final : public Kernel {
 public:
  SoftmaxKernel(const SoftmaxParams& p, const VecOps* vec)
      : p_(p), vec_(vec), name_(vec ? std::string("softmax_f32__") + vec->isa : "softmax_f32_ref") {}
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    if (vec_ != nullptr)
      softmax_f32_vec(*vec_, p_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.pool);
    else
      softmax_f32_ref(p_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  SoftmaxParams p_;
  const VecOps* vec_;
  std::string name_;
};

}  // namespace

Status softmax_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(parse_softmax(v).status());
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

Expected<std::unique_ptr<Kernel>> softmax_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(SoftmaxParams p, parse_softmax(v));
  return make_kernel<SoftmaxKernel>(p, p.inner == 1 ? vec_ops(config.isa) : nullptr);
}

uint64_t softmax_macs(const NodeView& v) { return output_numel_macs(v); }

}  // namespace synet::compute
