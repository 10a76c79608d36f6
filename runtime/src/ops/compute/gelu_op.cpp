// Gelu: SyNeT's fused op for x*0.5*(1+erf(x/sqrt(2))) (ONNX opset-20 Gelu, exact form).
#include <string>

#include "common/vecops_run.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/gelu_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

Status check_gelu(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"approximate", AttrType::kString}}));
  const std::string approx = v.node.attr_string("approximate", "none");
  if (approx != "none")
    return Unsupported(cat(v.where(), "attribute 'approximate' = '", approx, "' is not supported (only 'none')"));
  return require_float(v, 0, "X");
}

// vec == nullptr (kScalar) runs the reference kernel (std::erf); the vector
// kernels use vec_math.h's verf (|error| <= 3e-7).
class GeluKernel final : public Kernel {
 public:
  explicit GeluKernel(const VecOps* vec)
      : vec_(vec), name_(vec ? std::string("gelu_f32__") + vec->isa : "gelu_f32_ref") {}
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    if (vec_ != nullptr)
      gelu_f32_vec(*vec_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.inputs[0].numel(), a.pool);
    else
      gelu_f32_ref(a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.inputs[0].numel(), a.pool);
    return {};
  }

 private:
  const VecOps* vec_;
  std::string name_;
};

}  // namespace

Status gelu_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_gelu(v));
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

Expected<std::unique_ptr<Kernel>> gelu_create(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(check_gelu(v));
  return make_kernel<GeluKernel>(vec_ops(config.isa));
}

uint64_t gelu_macs(const NodeView& v) { return output_numel_macs(v); }

}  // namespace synet::compute
