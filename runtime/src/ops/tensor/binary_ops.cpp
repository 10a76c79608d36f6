// Add, Sub, Mul, Div, Pow, Equal with numpy broadcasting.
#include <array>
#include <string>

#include "common/vecops_run.h"
#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/elementwise_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

ref::BinaryOp to_binary_op(OpType op) {
  switch (op) {
    case OpType::kSub: return ref::BinaryOp::kSub;
    case OpType::kMul: return ref::BinaryOp::kMul;
    case OpType::kDiv: return ref::BinaryOp::kDiv;
    case OpType::kPow: return ref::BinaryOp::kPow;
    case OpType::kEqual: return ref::BinaryOp::kEqual;
    default: return ref::BinaryOp::kAdd;
  }
}

Status infer_binary(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  const OpType op = v.node.op;
  DType out_type;
  if (op == OpType::kPow) {
    SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "X", {DType::kFloat32}));
    SYNET_RETURN_IF_ERROR(check_dtype(v, 1, "Y", {DType::kFloat32, DType::kInt64, DType::kInt32}));
    out_type = DType::kFloat32;
  } else {
    if (op == OpType::kEqual) {
      SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "A", {DType::kFloat32, DType::kInt64, DType::kInt32, DType::kBool}));
      out_type = DType::kBool;
    } else {
      SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "A", {DType::kFloat32, DType::kInt64, DType::kInt32}));
      out_type = v.input(0)->dtype;
    }
    SYNET_RETURN_IF_ERROR(require_input(v, 1, "B"));
    if (v.input(1)->dtype != v.input(0)->dtype)
      return InvalidModel(cat(v.where(), "inputs must have the same dtype, got ", dtype_name(v.input(0)->dtype),
                              " and ", dtype_name(v.input(1)->dtype)));
  }
  Shape out;
  SYNET_RETURN_IF_ERROR(broadcast_shapes(v, {&v.input(0)->shape, &v.input(1)->shape}, &out));
  set_output(v, 0, out_type, out);
  return {};
}

// Float Add/Sub/Mul/Div on a kernel set other than kScalar run the vector
// kernels (exact: the same IEEE operation per element); everything else,
// and kScalar, runs binary_ref.
class BinaryKernel final : public Kernel {
 public:
  BinaryKernel(const NodeView& v, const VecOps* vec)
      : op_(to_binary_op(v.node.op)),
        a_type_(v.input(0)->dtype),
        b_type_(v.input(1)->dtype),
        b_numel_(v.input(1)->shape.numel()),
        where_(v.where()) {
    const std::array<Shape, 2> shapes = {v.input(0)->shape, v.input(1)->shape};
    plan_ = ref::make_broadcast_plan(v.outputs[0]->shape, shapes);
    if (vec != nullptr && a_type_ == DType::kFloat32 && b_type_ == DType::kFloat32 && binary_vectorised(op_))
      vec_ = vec;
    name_ = vec_ ? std::string("binary_f32__") + vec_->isa : "binary_ref";
  }
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& args) override {
    if (vec_ != nullptr) {
      binary_f32_vec(*vec_, op_, plan_, args.inputs[0].as<const float>(), args.inputs[1].as<const float>(),
                     args.outputs[0].as<float>(), args.pool);
      return {};
    }
    Status st = ref::binary_ref(op_, a_type_, b_type_, plan_, args.inputs[0].data, args.inputs[1].data, b_numel_,
                                args.outputs[0].data, args.pool);
    if (!st.ok()) return std::move(st).with_context(where_);
    return st;
  }

 private:
  ref::BinaryOp op_;
  DType a_type_, b_type_;
  int64_t b_numel_;
  std::string where_;
  ref::BroadcastPlan plan_;
  const VecOps* vec_ = nullptr;
  std::string name_;
};

Expected<std::unique_ptr<Kernel>> create_binary(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_binary));
  return make_kernel<BinaryKernel>(v, vec_ops(config.isa));
}

}  // namespace

OpDef binary_def(OpType op) {
  return OpDef{op, infer_binary, create_binary, output_numel_macs, /*inplace_ok=*/op != OpType::kEqual, /*is_view=*/false};
}

}  // namespace synet::tensor
