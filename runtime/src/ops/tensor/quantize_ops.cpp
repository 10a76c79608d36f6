// QuantizeLinear / DequantizeLinear (ONNX, per-tensor): the edges of INT8
// islands. The scale and zero point must be constants (the importer folds
// them); the zero point's dtype picks uint8 or int8, uint8 when absent.
#include <cmath>
#include <string>

#include "common/vecops.h"
#include "common/vecops_run.h"

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/quantize_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

struct QuantSpec {
  float scale = 1.f;
  int32_t zero_point = 0;
  DType qtype = DType::kUint8;
};

// Inputs 1 (scale, float32 scalar) and 2 (zero point, uint8/int8 scalar, optional).
Expected<QuantSpec> quant_spec(const NodeView& v) {
  QuantSpec q;
  const TensorInfo* s = v.input(1);
  if (s == nullptr) return InvalidModel(cat(v.where(), "required input 1 (scale) is missing"));
  if (s->dtype != DType::kFloat32 || s->shape.numel() != 1 || s->shape.rank > 1)
    return Unsupported(cat(v.where(), "scale '", s->name, "' is ", dtype_name(s->dtype), " ", s->shape.to_string(),
                           "; only a per-tensor float32 scale (one value) is supported"));
  if (!s->is_constant() || s->data == nullptr)
    return Unsupported(cat(v.where(), "scale '", s->name, "' must be a constant"));
  q.scale = s->as<float>()[0];
  if (!(std::isfinite(q.scale) && q.scale > 0.f))
    return InvalidModel(cat(v.where(), "scale = ", q.scale, " must be finite and > 0"));
  if (const TensorInfo* z = v.input(2)) {
    if ((z->dtype != DType::kUint8 && z->dtype != DType::kInt8) || z->shape.numel() != 1 || z->shape.rank > 1)
      return Unsupported(cat(v.where(), "zero point '", z->name, "' is ", dtype_name(z->dtype), " ",
                             z->shape.to_string(), "; only a per-tensor uint8 or int8 zero point is supported"));
    if (!z->is_constant() || z->data == nullptr)
      return Unsupported(cat(v.where(), "zero point '", z->name, "' must be a constant"));
    q.qtype = z->dtype;
    q.zero_point = z->dtype == DType::kUint8 ? int32_t{z->as<uint8_t>()[0]} : int32_t{z->as<int8_t>()[0]};
  }
  return q;
}

Status check_quant_node(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 3, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}}));  // ignored: per-tensor only
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "x"));
  return {};
}

Status infer_quantize(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_quant_node(v));
  SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "x", {DType::kFloat32}));
  SYNET_ASSIGN_OR_RETURN(QuantSpec q, quant_spec(v));
  set_output(v, 0, q.qtype, v.input(0)->shape);
  return {};
}

Status infer_dequantize(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_quant_node(v));
  SYNET_ASSIGN_OR_RETURN(QuantSpec q, quant_spec(v));
  if (v.input(0)->dtype != q.qtype)
    return InvalidModel(cat(v.where(), "x is ", dtype_name(v.input(0)->dtype), " but its zero point is ",
                            dtype_name(q.qtype), "; they must match"));
  set_output(v, 0, DType::kFloat32, v.input(0)->shape);
  return {};
}

// The reference kernels for kScalar, the kernel set's VecOps otherwise (the
// same bytes: tests/kernels/quantize_vec_test.cpp).
class QuantizeKernel final : public Kernel {
 public:
  QuantizeKernel(QuantSpec q, bool dequantize, const VecOps* vec) : q_(q), dequantize_(dequantize), vec_(vec) {
    name_ = std::string(dequantize ? "dequantize_" : "quantize_") + (q.qtype == DType::kUint8 ? "u8" : "s8") +
            (vec ? std::string("__") + vec->isa : std::string("_ref"));
  }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    const int64_t n = a.outputs[0].numel();
    const bool u8 = q_.qtype == DType::kUint8;
    const float s = q_.scale;
    const int32_t z = q_.zero_point;
    if (dequantize_) {
      float* y = a.outputs[0].as<float>();
      if (u8) {
        const auto* x = a.inputs[0].as<const uint8_t>();
        vec_ ? dequantize_u8_vec(*vec_, x, y, n, s, z, a.pool) : dequantize_u8_ref(x, y, n, s, z, a.pool);
      } else {
        const auto* x = a.inputs[0].as<const int8_t>();
        vec_ ? dequantize_s8_vec(*vec_, x, y, n, s, z, a.pool) : dequantize_s8_ref(x, y, n, s, z, a.pool);
      }
      return {};
    }
    const float* x = a.inputs[0].as<const float>();
    if (u8) {
      auto* y = a.outputs[0].as<uint8_t>();
      vec_ ? quantize_u8_vec(*vec_, x, y, n, s, z, a.pool) : quantize_u8_ref(x, y, n, s, z, a.pool);
    } else {
      auto* y = a.outputs[0].as<int8_t>();
      vec_ ? quantize_s8_vec(*vec_, x, y, n, s, z, a.pool) : quantize_s8_ref(x, y, n, s, z, a.pool);
    }
    return {};
  }

 private:
  QuantSpec q_;
  bool dequantize_;
  const VecOps* vec_;
  std::string name_;
};

Expected<std::unique_ptr<Kernel>> create_quantize(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_quantize));
  SYNET_ASSIGN_OR_RETURN(QuantSpec q, quant_spec(v));
  return make_kernel<QuantizeKernel>(q, false, vec_ops(config.isa));
}

Expected<std::unique_ptr<Kernel>> create_dequantize(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_dequantize));
  SYNET_ASSIGN_OR_RETURN(QuantSpec q, quant_spec(v));
  return make_kernel<QuantizeKernel>(q, true, vec_ops(config.isa));
}

}  // namespace

OpDef quantize_linear_def() {
  return OpDef{OpType::kQuantizeLinear, infer_quantize, create_quantize, nullptr, false, false};
}
OpDef dequantize_linear_def() {
  return OpDef{OpType::kDequantizeLinear, infer_dequantize, create_dequantize, nullptr, false, false};
}

}  // namespace synet::tensor
