// Transpose and Slice: both are strided copies of the input.
#include <array>
#include <limits>
#include <vector>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/strided_copy_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

std::array<int64_t, kMaxRank> contiguous_strides(const Shape& s) {
  std::array<int64_t, kMaxRank> st{};
  int64_t acc = 1;
  for (int d = s.rank - 1; d >= 0; --d) {
    st[static_cast<size_t>(d)] = acc;
    acc *= s[d];
  }
  return st;
}

class StridedCopyKernel final : public Kernel {
 public:
  StridedCopyKernel(const char* name, const ref::StridedCopy& plan) : name_(name), plan_(plan) {}
  const char* name() const override { return name_; }
  Status run(const KernelArgs& args) override {
    ref::strided_copy_ref(plan_, args.inputs[0].data, args.outputs[0].data, args.pool);
    return {};
  }

 private:
  const char* name_;
  ref::StridedCopy plan_;
};

// ---- Transpose ----

Expected<std::vector<int64_t>> transpose_perm(const NodeView& v) {
  const int rank = v.input(0)->shape.rank;
  std::vector<int64_t> perm = v.node.attr_ints("perm");
  if (v.node.find_attr("perm") == nullptr) {
    for (int d = rank - 1; d >= 0; --d) perm.push_back(d);
    return perm;
  }
  if (perm.size() != static_cast<size_t>(rank))
    return InvalidModel(cat(v.where(), "attribute 'perm' has ", perm.size(), " entries but the input has rank ", rank));
  std::array<bool, kMaxRank> seen{};
  for (size_t i = 0; i < perm.size(); ++i) {
    int64_t p = perm[i];
    if (p < 0) p += rank;  // onnxruntime accepts negative entries; so do we
    if (p < 0 || p >= rank || seen[static_cast<size_t>(p)])
      return InvalidModel(cat(v.where(), "attribute 'perm' is not a permutation of 0..", rank - 1, " (entry ", i,
                              " = ", perm[i], ")"));
    seen[static_cast<size_t>(p)] = true;
    perm[i] = p;
  }
  return perm;
}

Status infer_transpose(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"perm", AttrType::kInts}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> perm, transpose_perm(v));
  const Shape& in = v.input(0)->shape;
  Shape out;
  out.rank = in.rank;
  for (int d = 0; d < in.rank; ++d) out[d] = in[static_cast<int>(perm[static_cast<size_t>(d)])];
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

Expected<std::unique_ptr<Kernel>> create_transpose(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_transpose));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> perm, transpose_perm(v));
  const Shape& in = v.input(0)->shape;
  const auto in_strides = contiguous_strides(in);
  std::array<int64_t, kMaxRank> dims{}, strides{};
  for (int d = 0; d < in.rank; ++d) {
    const size_t p = static_cast<size_t>(perm[static_cast<size_t>(d)]);
    dims[static_cast<size_t>(d)] = in.dims[p];
    strides[static_cast<size_t>(d)] = in_strides[p];
  }
  return make_kernel<StridedCopyKernel>(
      "transpose_ref", ref::make_strided_copy(in.rank, dims.data(), strides.data(), 0, dtype_size(v.input(0)->dtype)));
}

// ---- Slice ----

struct SliceSpec {
  std::array<int64_t, kMaxRank> start{};
  std::array<int64_t, kMaxRank> step{};
  Shape out;
};

// starts/ends/axes/steps come from constant inputs (opset 10+) or, for opset-1
// models, from attributes of the same names.
Expected<std::vector<int64_t>> slice_param(const NodeView& v, size_t input, const char* name, bool* present) {
  *present = true;
  if (v.num_inputs() > 1) {
    if (v.input(input) == nullptr) {
      *present = false;
      return std::vector<int64_t>{};
    }
    return const_ints(v, input, name);
  }
  *present = v.node.find_attr(name) != nullptr;
  return v.node.attr_ints(name);
}

Expected<SliceSpec> compute_slice(const NodeView& v) {
  const Shape& in = v.input(0)->shape;
  const int rank = in.rank;
  bool has_starts, has_ends, has_axes, has_steps;
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> starts, slice_param(v, 1, "starts", &has_starts));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> ends, slice_param(v, 2, "ends", &has_ends));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> axes, slice_param(v, 3, "axes", &has_axes));
  std::vector<int64_t> steps;
  has_steps = false;
  if (v.num_inputs() > 1) {
    SYNET_ASSIGN_OR_RETURN(steps, slice_param(v, 4, "steps", &has_steps));
  }
  if (!has_starts || !has_ends) return InvalidModel(cat(v.where(), "'starts' and 'ends' are required"));
  const size_t n = starts.size();
  if (ends.size() != n || (has_axes && axes.size() != n) || (has_steps && steps.size() != n))
    return InvalidModel(cat(v.where(), "starts/ends/axes/steps must have the same length, got ", starts.size(), "/",
                            ends.size(), "/", has_axes ? axes.size() : n, "/", has_steps ? steps.size() : n));
  if (n > static_cast<size_t>(rank))
    return InvalidModel(cat(v.where(), "slices ", n, " axes but the input has rank ", rank));
  SliceSpec spec;
  spec.out = in;
  for (int d = 0; d < rank; ++d) spec.step[static_cast<size_t>(d)] = 1;
  std::array<bool, kMaxRank> seen{};
  for (size_t i = 0; i < n; ++i) {
    const int64_t raw_axis = has_axes ? axes[i] : static_cast<int64_t>(i);
    SYNET_ASSIGN_OR_RETURN(int axis, mark_axis(v, raw_axis, rank, cat("axes[", i, "]"), seen));
    int64_t step = has_steps ? steps[i] : 1;
    if (step == 0) return InvalidModel(cat(v.where(), "steps[", i, "] is 0; steps must be non-zero"));
    const int64_t dim = in[axis];
    int64_t start = starts[i], end = ends[i];
    if (start < 0) start += dim;
    if (end < 0) end += dim;
    int64_t len;
    if (step > 0) {
      start = start < 0 ? 0 : (start > dim ? dim : start);
      end = end < 0 ? 0 : (end > dim ? dim : end);
      // A step beyond the dim selects at most one element; capping it keeps
      // the arithmetic below (and the kernel's strides) free of overflow.
      if (step > dim) step = dim + 1;
      len = end > start ? (end - start + step - 1) / step : 0;
    } else {
      start = start < 0 ? 0 : (start > dim - 1 ? dim - 1 : start);
      end = end < -1 ? -1 : (end > dim - 1 ? dim - 1 : end);
      if (step < -dim) step = -(dim + 1);
      len = start > end ? (start - end - step - 1) / (-step) : 0;
    }
    if (dim == 0) len = 0;
    spec.start[static_cast<size_t>(axis)] = len > 0 ? start : 0;
    spec.step[static_cast<size_t>(axis)] = step;
    spec.out[axis] = len;
  }
  return spec;
}

Status infer_slice(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 5, 1, 1));
  if (v.num_inputs() == 1) {
    SYNET_RETURN_IF_ERROR(check_attrs(
        v, {{"starts", AttrType::kInts}, {"ends", AttrType::kInts}, {"axes", AttrType::kInts}}));
  } else {
    SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  }
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  SYNET_ASSIGN_OR_RETURN(SliceSpec spec, compute_slice(v));
  set_output(v, 0, v.input(0)->dtype, spec.out);
  return {};
}

Expected<std::unique_ptr<Kernel>> create_slice(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_slice));
  SYNET_ASSIGN_OR_RETURN(SliceSpec spec, compute_slice(v));
  const Shape& in = v.input(0)->shape;
  const auto in_strides = contiguous_strides(in);
  std::array<int64_t, kMaxRank> strides{};
  int64_t offset = 0;
  for (int d = 0; d < in.rank; ++d) {
    const size_t ud = static_cast<size_t>(d);
    offset += spec.start[ud] * in_strides[ud];
    strides[ud] = spec.step[ud] * in_strides[ud];
  }
  return make_kernel<StridedCopyKernel>(
      "slice_ref",
      ref::make_strided_copy(in.rank, spec.out.dims.data(), strides.data(), offset, dtype_size(v.input(0)->dtype)));
}

}  // namespace

OpDef transpose_def() { return OpDef{OpType::kTranspose, infer_transpose, create_transpose, nullptr, false, false}; }
OpDef slice_def() { return OpDef{OpType::kSlice, infer_slice, create_slice, nullptr, false, false}; }

}  // namespace synet::tensor
