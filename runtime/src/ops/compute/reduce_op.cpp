// ReduceMean, ReduceSum, ReduceL2, ReduceMax. Axes come from the `axes`
// attribute (opset < 18) or a constant second input (ReduceSum opset 13+);
// both forms are accepted for every reduce op.
#include <cstring>

#include "common/reduce_rows.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ref/reduce_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

struct ReducePlan {
  Shape out;
  ReduceParams p;
  bool identity = false;  // noop_with_empty_axes with no axes
};

Expected<ReduceKind> reduce_kind(const NodeView& v) {
  switch (v.node.op) {
    case OpType::kReduceSum: return ReduceKind::kSum;
    case OpType::kReduceMean: return ReduceKind::kMean;
    case OpType::kReduceL2: return ReduceKind::kL2;
    case OpType::kReduceMax: return ReduceKind::kMax;
    default: return Internal(cat(v.where(), "not a reduce op"));
  }
}

Expected<ReducePlan> plan_reduce(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(ReduceKind kind, reduce_kind(v));
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axes", AttrType::kInts},
                                        {"keepdims", AttrType::kInt},
                                        {"noop_with_empty_axes", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "data"));
  const int64_t keepdims = v.node.attr_int("keepdims", 1);
  const int64_t noop = v.node.attr_int("noop_with_empty_axes", 0);
  if (keepdims != 0 && keepdims != 1)
    return InvalidModel(cat(v.where(), "attribute 'keepdims' = ", keepdims, " must be 0 or 1"));
  if (noop != 0 && noop != 1)
    return InvalidModel(cat(v.where(), "attribute 'noop_with_empty_axes' = ", noop, " must be 0 or 1"));

  std::vector<int64_t> axes = v.node.attr_ints("axes");
  if (v.input(1) != nullptr) {
    if (v.node.find_attr("axes"))
      return InvalidModel(cat(v.where(), "axes are given both as attribute 'axes' and as input 1; use one"));
    SYNET_ASSIGN_OR_RETURN(axes, const_ints(v, 1, "axes"));
  }
  const Shape& x = v.input(0)->shape;
  bool reduced[kMaxRank] = {};
  for (int64_t a : axes) {
    SYNET_RETURN_IF_ERROR(mark_axis(v, a, x.rank, "axis in 'axes'", reduced).status());
  }
  ReducePlan plan;
  if (axes.empty()) {
    if (noop == 1) {
      plan.identity = true;
      plan.out = x;
      return plan;
    }
    for (int d = 0; d < x.rank; ++d) reduced[d] = true;
  }
  for (int d = 0; d < x.rank; ++d) {
    if (!reduced[d])
      plan.out[plan.out.rank++] = x[d];
    else if (keepdims)
      plan.out[plan.out.rank++] = 1;
  }
  plan.p = make_reduce_params(kind, x.rank, x.dims.data(), reduced);
  return plan;
}

class ReduceKernel final : public Kernel {
 public:
  explicit ReduceKernel(const ReducePlan& plan, bool allow_rows) : plan_(plan) {
    // [outer, red, inner] with a row long enough to vectorise: the row form.
    rows_ = allow_rows && !plan.identity && reduce_rows_shape(plan.p, &outer_, &red_, &inner_) && inner_ >= 16;
  }
  const char* name() const override { return rows_ ? "reduce_rows_f32" : "reduce_f32_ref"; }
  Status run(const KernelArgs& a) override {
    if (plan_.identity) {
      const auto n = static_cast<size_t>(a.inputs[0].numel());
      if (n > 0 && a.outputs[0].data != a.inputs[0].data)
        std::memcpy(a.outputs[0].data, a.inputs[0].data, n * sizeof(float));
      return {};
    }
    if (rows_) {
      reduce_rows_f32(plan_.p.kind, outer_, red_, inner_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(),
                      a.pool);
      return {};
    }
    reduce_f32_ref(plan_.p, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  ReducePlan plan_;
  bool rows_ = false;
  int64_t outer_ = 1, red_ = 1, inner_ = 1;
};

}  // namespace

Status reduce_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(ReducePlan plan, plan_reduce(v));
  set_output(v, 0, DType::kFloat32, plan.out);
  return {};
}

Expected<std::unique_ptr<Kernel>> reduce_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(ReducePlan plan, plan_reduce(v));
  return make_kernel<ReduceKernel>(plan, config.isa != IsaLevel::kScalar);
}

uint64_t reduce_macs(const NodeView& v) {
  const TensorInfo* x = v.input(0);
  return x ? mul_macs({x->shape.numel()}) : 0;
}

}  // namespace synet::compute
