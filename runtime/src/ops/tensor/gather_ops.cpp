// Gather (ONNX semantics: out = data[..., indices, ...] along `axis`).
#include <string>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/gather_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

Status infer_gather(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  SYNET_RETURN_IF_ERROR(check_dtype(v, 1, "indices", {DType::kInt64, DType::kInt32}));
  const Shape& data = v.input(0)->shape;
  const TensorInfo& idx = *v.input(1);
  const int64_t raw = v.node.attr_int("axis", 0);
  SYNET_ASSIGN_OR_RETURN(int axis, normalize_axis(v, raw, data.rank, "attribute 'axis'"));
  if (data.rank - 1 + idx.shape.rank > kMaxRank)
    return Unsupported(cat(v.where(), "output rank ", data.rank - 1 + idx.shape.rank, " exceeds the maximum of ",
                           kMaxRank));
  // Constant indices are checked now so a bad model fails at load, not at run.
  if (idx.is_constant()) {
    const int64_t dim = data[axis];
    for (int64_t j = 0; j < idx.shape.numel(); ++j) {
      const int64_t k = idx.dtype == DType::kInt64 ? idx.as<int64_t>()[j] : idx.as<int32_t>()[j];
      if (k < -dim || k >= dim)
        return InvalidModel(cat(v.where(), "constant index ", k, " (position ", j, " of '", idx.name,
                                "') is out of range for axis ", raw, " of dimension ", dim));
    }
  }
  Shape out;
  for (int d = 0; d < axis; ++d) out[out.rank++] = data[d];
  for (int d = 0; d < idx.shape.rank; ++d) out[out.rank++] = idx.shape[d];
  for (int d = axis + 1; d < data.rank; ++d) out[out.rank++] = data[d];
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

class GatherKernel final : public Kernel {
 public:
  explicit GatherKernel(const NodeView& v) : where_(v.where()) {
    const Shape& data = v.input(0)->shape;
    const int64_t raw = v.node.attr_int("axis", 0);
    const int axis = static_cast<int>(raw < 0 ? raw + data.rank : raw);
    int64_t inner = 1;
    for (int d = 0; d < data.rank; ++d) {
      if (d < axis) p_.outer *= data[d];
      if (d > axis) inner *= data[d];
    }
    p_.axis_dim = data[axis];
    p_.num_indices = v.input(1)->shape.numel();
    p_.inner_bytes = static_cast<size_t>(inner) * dtype_size(v.input(0)->dtype);
    p_.indices_int64 = v.input(1)->dtype == DType::kInt64;
  }
  const char* name() const override { return "gather_ref"; }
  Status run(const KernelArgs& args) override {
    const int64_t bad = ref::gather_ref(p_, args.inputs[0].data, args.inputs[1].data, args.outputs[0].data, args.pool);
    if (bad < 0) return {};
    const int64_t k = p_.indices_int64 ? args.inputs[1].as<const int64_t>()[bad]
                                       : static_cast<int64_t>(args.inputs[1].as<const int32_t>()[bad]);
    return RuntimeError(cat(where_, "index ", k, " at position ", bad, " is out of range for an axis of dimension ",
                            p_.axis_dim, " (valid: ", -p_.axis_dim, "..", p_.axis_dim - 1, ")"));
  }

 private:
  std::string where_;
  ref::GatherParams p_;
};

Expected<std::unique_ptr<Kernel>> create_gather(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_gather));
  return make_kernel<GatherKernel>(v);
}

}  // namespace

OpDef gather_def() { return OpDef{OpType::kGather, infer_gather, create_gather, nullptr, false, false}; }

}  // namespace synet::tensor
