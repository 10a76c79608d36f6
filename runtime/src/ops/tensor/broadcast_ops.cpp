// Where and Expand: byte-generic broadcasting moves.
#include <array>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/broadcast_copy_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

Status infer_where(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 3, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  SYNET_RETURN_IF_ERROR(check_dtype(v, 0, "condition", {DType::kBool}));
  SYNET_RETURN_IF_ERROR(require_input(v, 1, "X"));
  SYNET_RETURN_IF_ERROR(require_input(v, 2, "Y"));
  if (v.input(1)->dtype != v.input(2)->dtype)
    return InvalidModel(cat(v.where(), "X and Y must have the same dtype, got ", dtype_name(v.input(1)->dtype),
                            " and ", dtype_name(v.input(2)->dtype)));
  Shape out;
  SYNET_RETURN_IF_ERROR(broadcast_shapes(v, {&v.input(0)->shape, &v.input(1)->shape, &v.input(2)->shape}, &out));
  set_output(v, 0, v.input(1)->dtype, out);
  return {};
}

class WhereKernel final : public Kernel {
 public:
  explicit WhereKernel(const NodeView& v) : elem_(dtype_size(v.input(1)->dtype)) {
    const std::array<Shape, 3> shapes = {v.input(0)->shape, v.input(1)->shape, v.input(2)->shape};
    plan_ = ref::make_broadcast_plan(v.outputs[0]->shape, shapes);
  }
  const char* name() const override { return "where_ref"; }
  Status run(const KernelArgs& args) override {
    ref::where_ref(plan_, args.inputs[0].as<const uint8_t>(), args.inputs[1].data, args.inputs[2].data,
                   args.outputs[0].data, elem_, args.pool);
    return {};
  }

 private:
  size_t elem_;
  ref::BroadcastPlan plan_;
};

Expected<std::unique_ptr<Kernel>> create_where(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_where));
  return make_kernel<WhereKernel>(v);
}

Status infer_expand(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "input"));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> dims, const_ints(v, 1, "shape"));
  SYNET_ASSIGN_OR_RETURN(Shape target, shape_from_ints(v, dims, "shape input"));
  Shape out;
  SYNET_RETURN_IF_ERROR(broadcast_shapes(v, {&v.input(0)->shape, &target}, &out));
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

class ExpandKernel final : public Kernel {
 public:
  explicit ExpandKernel(const NodeView& v) : elem_(dtype_size(v.input(0)->dtype)) {
    const std::array<Shape, 1> shapes = {v.input(0)->shape};
    plan_ = ref::make_broadcast_plan(v.outputs[0]->shape, shapes);
  }
  const char* name() const override { return "expand_ref"; }
  Status run(const KernelArgs& args) override {
    ref::expand_ref(plan_, args.inputs[0].data, args.outputs[0].data, elem_, args.pool);
    return {};
  }

 private:
  size_t elem_;
  ref::BroadcastPlan plan_;
};

Expected<std::unique_ptr<Kernel>> create_expand(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_expand));
  return make_kernel<ExpandKernel>(v);
}

}  // namespace

OpDef where_def() { return OpDef{OpType::kWhere, infer_where, create_where, nullptr, false, false}; }
OpDef expand_def() { return OpDef{OpType::kExpand, infer_expand, create_expand, nullptr, false, false}; }

}  // namespace synet::tensor
