// BatchNormalization, inference form. The importer folds most of these into
// Conv; this is the fallback for the rest.
#include <cmath>

#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/batchnorm_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

Expected<BatchNormParams> parse_batchnorm(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 5, 5, 1, 5));
  SYNET_RETURN_IF_ERROR(check_attrs(
      v, {{"epsilon", AttrType::kFloat}, {"momentum", AttrType::kFloat}, {"training_mode", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(reject_extra_outputs(v, 1, "training statistics"));
  const int64_t training = v.node.attr_int("training_mode", 0);
  if (training != 0)
    return Unsupported(cat(v.where(), "attribute 'training_mode' = ", training, " is not supported (inference only)"));
  const char* names[] = {"X", "scale", "B", "input_mean", "input_var"};
  for (size_t i = 0; i < 5; ++i) SYNET_RETURN_IF_ERROR(require_float(v, i, names[i]));
  const Shape& x = v.input(0)->shape;
  if (x.rank < 2)
    return InvalidModel(cat(v.where(), "input X has shape ", x.to_string(), "; expected [N, C, ...] (rank >= 2)"));
  for (size_t i = 1; i < 5; ++i) {
    const Shape& s = v.input(i)->shape;
    if (s.rank != 1 || s[0] != x[1])
      return InvalidModel(cat(v.where(), "input ", i, " (", names[i], ") has shape ", s.to_string(), "; expected [",
                              x[1], "] (the channel count of X)"));
  }
  BatchNormParams p;
  p.epsilon = v.node.attr_float("epsilon", 1e-5f);
  if (!(p.epsilon >= 0.f) || std::isinf(p.epsilon))
    return InvalidModel(cat(v.where(), "attribute 'epsilon' = ", p.epsilon, " must be a finite value >= 0"));
  p.batch = x[0];
  p.channels = x[1];
  p.spatial = 1;
  for (int d = 2; d < x.rank; ++d) p.spatial *= x[d];
  return p;
}

class BatchNormKernel final : public Kernel {
 public:
  explicit BatchNormKernel(const BatchNormParams& p) : p_(p) {}
  const char* name() const override { return "batchnorm_f32_ref"; }
  Status run(const KernelArgs& a) override {
    batchnorm_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), a.inputs[2].as<const float>(),
                      a.inputs[3].as<const float>(), a.inputs[4].as<const float>(), a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  BatchNormParams p_;
};

}  // namespace

Status batchnorm_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(parse_batchnorm(v).status());
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

Expected<std::unique_ptr<Kernel>> batchnorm_create(const NodeView& v, const KernelConfig&) {
  SYNET_ASSIGN_OR_RETURN(BatchNormParams p, parse_batchnorm(v));
  return make_kernel<BatchNormKernel>(p);
}

uint64_t batchnorm_macs(const NodeView& v) { return output_numel_macs(v); }

}  // namespace synet::compute
