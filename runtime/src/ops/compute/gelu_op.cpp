// Gelu: SyNeT's fused op for x*0.5*(1+erf(x/sqrt(2))) (ONNX opset-20 Gelu, exact form).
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

class GeluKernel final : public Kernel {
 public:
  const char* name() const override { return "gelu_f32_ref"; }
  Status run(const KernelArgs& a) override {
    gelu_f32_ref(a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.inputs[0].numel(), a.pool);
    return {};
  }
};

}  // namespace

Status gelu_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_gelu(v));
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

Expected<std::unique_ptr<Kernel>> gelu_create(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(check_gelu(v));
  return make_kernel<GeluKernel>();
}

uint64_t gelu_macs(const NodeView& v) { return output_numel_macs(v); }

}  // namespace synet::compute
