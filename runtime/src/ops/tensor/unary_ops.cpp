// Unary activations/math (Relu ... Tanh, Neg) and Clip.
#include <cstring>
#include <limits>
#include <string>

#include "common/vecops_run.h"
#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/unary_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

ref::UnaryOp to_unary_op(OpType op) {
  switch (op) {
    case OpType::kSigmoid: return ref::UnaryOp::kSigmoid;
    case OpType::kHardSigmoid: return ref::UnaryOp::kHardSigmoid;
    case OpType::kHardSwish: return ref::UnaryOp::kHardSwish;
    case OpType::kErf: return ref::UnaryOp::kErf;
    case OpType::kSqrt: return ref::UnaryOp::kSqrt;
    case OpType::kNeg: return ref::UnaryOp::kNeg;
    case OpType::kExp: return ref::UnaryOp::kExp;
    case OpType::kTanh: return ref::UnaryOp::kTanh;
    default: return ref::UnaryOp::kRelu;
  }
}

Status infer_unary(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  if (v.node.op == OpType::kHardSigmoid) {
    SYNET_RETURN_IF_ERROR(check_attrs(v, {{"alpha", AttrType::kFloat}, {"beta", AttrType::kFloat}}));
  } else {
    SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  }
  if (v.node.op == OpType::kNeg) {
    SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "X", {DType::kFloat32, DType::kInt64, DType::kInt32}));
  } else {
    SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "X", {DType::kFloat32}));
  }
  set_output(v, 0, v.input(0)->dtype, v.input(0)->shape);
  return {};
}

// Float ops that unary_vectorised() accepts run the vector kernels on a kernel
// set other than kScalar; integer Neg, Exp, Sqrt and kScalar run unary_ref.
class UnaryKernel final : public Kernel {
 public:
  UnaryKernel(const NodeView& v, const VecOps* vec) : op_(to_unary_op(v.node.op)), dtype_(v.input(0)->dtype) {
    params_.alpha = v.node.attr_float("alpha", 0.2f);
    params_.beta = v.node.attr_float("beta", 0.5f);
    if (vec != nullptr && dtype_ == DType::kFloat32 && unary_vectorised(op_)) vec_ = vec;
    name_ = vec_ ? std::string("unary_f32__") + vec_->isa : "unary_ref";
  }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& args) override {
    const TensorRef& in = args.inputs[0];
    const TensorRef& out = args.outputs[0];
    const int64_t n = out.numel();
    if (dtype_ == DType::kInt64) {
      ref::neg_i64(in.as<const int64_t>(), out.as<int64_t>(), n, args.pool);
    } else if (dtype_ == DType::kInt32) {
      ref::neg_i32(in.as<const int32_t>(), out.as<int32_t>(), n, args.pool);
    } else if (vec_ != nullptr) {
      unary_f32_vec(*vec_, op_, params_, in.as<const float>(), out.as<float>(), n, args.pool);
    } else {
      ref::unary_f32(op_, params_, in.as<const float>(), out.as<float>(), n, args.pool);
    }
    return {};
  }

 private:
  ref::UnaryOp op_;
  DType dtype_;
  ref::UnaryParams params_;
  const VecOps* vec_ = nullptr;
  std::string name_;
};

Expected<std::unique_ptr<Kernel>> create_unary(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_unary));
  return make_kernel<UnaryKernel>(v, vec_ops(config.isa));
}

// ---- Clip ----

Status check_bound(const NodeView& v, size_t i, const char* what) {
  if (v.input(i) == nullptr) return {};
  SYNET_RETURN_IF_ERROR(require_input(v, i, what));
  const TensorInfo& t = *v.input(i);
  if (t.dtype != v.input(0)->dtype)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") has dtype ", dtype_name(t.dtype),
                            " but X is ", dtype_name(v.input(0)->dtype)));
  if (t.shape.numel() != 1 || t.shape.rank > 1)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") must be a scalar, got shape ", t.shape.to_string()));
  return {};
}

Status infer_clip(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 3, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"min", AttrType::kFloat}, {"max", AttrType::kFloat}}));
  SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "input", {DType::kFloat32, DType::kInt64}));
  SYNET_RETURN_IF_ERROR(check_bound(v, 1, "min"));
  SYNET_RETURN_IF_ERROR(check_bound(v, 2, "max"));
  set_output(v, 0, v.input(0)->dtype, v.input(0)->shape);
  return {};
}

// Bounds come from (in priority order) a constant input read here, a runtime
// input read in run(), the opset-6 attribute, or the dtype's full range.
struct Bound {
  bool from_input = false;
  double value = 0;
};

Bound make_bound(const NodeView& v, size_t i, const char* attr, double fallback) {
  Bound b;
  const TensorInfo* t = v.input(i);
  if (t == nullptr) {
    b.value = v.node.find_attr(attr) ? static_cast<double>(v.node.attr_float(attr, 0.f)) : fallback;
  } else if (t->is_constant()) {
    b.value = t->dtype == DType::kFloat32 ? static_cast<double>(t->as<float>()[0])
                                          : static_cast<double>(t->as<int64_t>()[0]);
  } else {
    b.from_input = true;
  }
  return b;
}

// Float Clip runs the vector kernel (exact) on a kernel set other than kScalar.
class ClipKernel final : public Kernel {
 public:
  ClipKernel(const NodeView& v, const VecOps* vec)
      : dtype_(v.input(0)->dtype), vec_(dtype_ == DType::kFloat32 ? vec : nullptr) {
    name_ = vec_ ? std::string("clip_f32__") + vec_->isa : "clip_ref";
    const bool f = dtype_ == DType::kFloat32;
    lo_ = make_bound(v, 1, "min", f ? -std::numeric_limits<double>::infinity() : 0);
    hi_ = make_bound(v, 2, "max", f ? std::numeric_limits<double>::infinity() : 0);
    if (v.input(1) && v.input(1)->is_constant() && !f) lo_i_ = v.input(1)->as<int64_t>()[0];
    if (v.input(2) && v.input(2)->is_constant() && !f) hi_i_ = v.input(2)->as<int64_t>()[0];
  }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& args) override {
    const TensorRef& in = args.inputs[0];
    const TensorRef& out = args.outputs[0];
    auto runtime_input = [&](size_t i) -> const TensorRef* {
      return i < args.inputs.size() && args.inputs[i].present() ? &args.inputs[i] : nullptr;
    };
    if (dtype_ == DType::kFloat32) {
      float lo = static_cast<float>(lo_.value), hi = static_cast<float>(hi_.value);
      if (lo_.from_input && runtime_input(1)) lo = runtime_input(1)->as<const float>()[0];
      if (hi_.from_input && runtime_input(2)) hi = runtime_input(2)->as<const float>()[0];
      if (vec_ != nullptr)
        clip_f32_vec(*vec_, in.as<const float>(), out.as<float>(), out.numel(), lo, hi, args.pool);
      else
        ref::clip_f32(in.as<const float>(), out.as<float>(), out.numel(), lo, hi, args.pool);
    } else {
      int64_t lo = lo_i_, hi = hi_i_;
      if (lo_.from_input && runtime_input(1)) lo = runtime_input(1)->as<const int64_t>()[0];
      if (hi_.from_input && runtime_input(2)) hi = runtime_input(2)->as<const int64_t>()[0];
      ref::clip_i64(in.as<const int64_t>(), out.as<int64_t>(), out.numel(), lo, hi, args.pool);
    }
    return {};
  }

 private:
  DType dtype_;
  const VecOps* vec_;
  std::string name_;
  Bound lo_, hi_;
  int64_t lo_i_ = std::numeric_limits<int64_t>::min();
  int64_t hi_i_ = std::numeric_limits<int64_t>::max();
};

Expected<std::unique_ptr<Kernel>> create_clip(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_clip));
  return make_kernel<ClipKernel>(v, vec_ops(config.isa));
}

}  // namespace

OpDef unary_def(OpType op) { return OpDef{op, infer_unary, create_unary, output_numel_macs, true, false}; }
OpDef clip_def() { return OpDef{OpType::kClip, infer_clip, create_clip, output_numel_macs, true, false}; }

}  // namespace synet::tensor
