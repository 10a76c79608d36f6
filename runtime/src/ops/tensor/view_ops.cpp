// Reshape, Flatten, Squeeze, Unsqueeze, Identity: the output is the input's
// bytes under a new shape. The planner normally aliases the two buffers; when
// it does not, the kernel copies.
#include <array>
#include <cstring>
#include <vector>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

class ViewKernel final : public Kernel {
 public:
  explicit ViewKernel(size_t nbytes) : nbytes_(nbytes) {}
  const char* name() const override { return "view_ref"; }
  Status run(const KernelArgs& args) override {
    if (args.outputs[0].data != args.inputs[0].data && nbytes_ > 0)
      std::memmove(args.outputs[0].data, args.inputs[0].data, nbytes_);
    return {};
  }

 private:
  size_t nbytes_;
};

// ---- Reshape ----

Status infer_reshape(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"allowzero", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> dims, const_ints(v, 1, "shape"));
  const Shape& in = v.input(0)->shape;
  const bool allowzero = v.node.attr_int("allowzero", 0) != 0;
  if (dims.size() > static_cast<size_t>(kMaxRank))
    return Unsupported(cat(v.where(), "target rank ", dims.size(), " exceeds the maximum of ", kMaxRank));
  int infer_at = -1;
  bool has_zero = false;
  int64_t known = 1;
  for (size_t i = 0; i < dims.size(); ++i) {
    const int64_t d = dims[i];
    if (d == -1) {
      if (infer_at >= 0) return InvalidModel(cat(v.where(), "shape input has more than one -1 (at ", infer_at, " and ", i, ")"));
      infer_at = static_cast<int>(i);
      continue;
    }
    if (d < -1) return InvalidModel(cat(v.where(), "shape input has invalid dimension ", d, " at index ", i));
    if (d == 0 && !allowzero) {
      if (i >= static_cast<size_t>(in.rank))
        return InvalidModel(cat(v.where(), "shape input has 0 at index ", i, " (copy input dim) but the input has rank ",
                                in.rank));
      dims[i] = in[static_cast<int>(i)];
    }
    if (d == 0 && allowzero) has_zero = true;
  }
  if (has_zero && infer_at >= 0)
    return InvalidModel(cat(v.where(), "with allowzero=1 the shape input cannot contain both 0 and -1"));
  // Validate the explicit dims before multiplying them.
  for (size_t i = 0; i < dims.size(); ++i)
    if (static_cast<int>(i) != infer_at && dims[i] > kMaxElems)
      return InvalidModel(cat(v.where(), "shape input dimension ", dims[i], " at index ", i, " is too large"));
  for (size_t i = 0; i < dims.size(); ++i) {
    if (static_cast<int>(i) == infer_at) continue;
    known *= dims[i];
    if (known > kMaxElems) return InvalidModel(cat(v.where(), "target shape is too large"));
  }
  const int64_t numel = in.numel();
  if (infer_at >= 0) {
    if (known == 0 || numel % known != 0)
      return InvalidModel(cat(v.where(), "cannot infer the -1 dimension: ", numel, " elements (input ",
                              in.to_string(), ") are not divisible by ", known));
    dims[static_cast<size_t>(infer_at)] = numel / known;
  }
  SYNET_ASSIGN_OR_RETURN(Shape out, shape_from_ints(v, dims, "target shape"));
  if (out.numel() != numel)
    return InvalidModel(cat(v.where(), "cannot reshape ", in.to_string(), " (", numel, " elements) into ",
                            out.to_string(), " (", out.numel(), " elements)"));
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

// ---- Flatten ----

Status infer_flatten(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "input"));
  const Shape& in = v.input(0)->shape;
  int64_t axis = v.node.attr_int("axis", 1);
  if (axis < -in.rank || axis > in.rank)
    return InvalidModel(cat(v.where(), "attribute 'axis' = ", axis, " is out of range for rank ", in.rank, " (valid: ",
                            -in.rank, "..", in.rank, ")"));
  if (axis < 0) axis += in.rank;
  int64_t outer = 1, inner = 1;
  for (int d = 0; d < in.rank; ++d) (d < axis ? outer : inner) *= in[d];
  set_output(v, 0, v.input(0)->dtype, Shape{outer, inner});
  return {};
}

// ---- Squeeze / Unsqueeze ----

// Opset 13 passes axes as a constant input, earlier opsets as an attribute.
Expected<std::vector<int64_t>> axes_param(const NodeView& v, bool* present) {
  if (v.input(1) != nullptr) {
    *present = true;
    return const_ints(v, 1, "axes");
  }
  *present = v.node.find_attr("axes") != nullptr;
  return v.node.attr_ints("axes");
}

Status infer_squeeze(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axes", AttrType::kInts}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  const Shape& in = v.input(0)->shape;
  bool present;
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> axes, axes_param(v, &present));
  std::array<bool, kMaxRank> drop{};
  if (!present) {
    for (int d = 0; d < in.rank; ++d) drop[static_cast<size_t>(d)] = in[d] == 1;
  }
  for (size_t i = 0; i < axes.size(); ++i) {
    SYNET_ASSIGN_OR_RETURN(int a, mark_axis(v, axes[i], in.rank, cat("axes[", i, "]"), drop));
    if (in[a] != 1)
      return InvalidModel(cat(v.where(), "cannot squeeze axis ", axes[i], ": its dimension is ", in[a], ", not 1"));
  }
  Shape out;
  for (int d = 0; d < in.rank; ++d)
    if (!drop[static_cast<size_t>(d)]) out[out.rank++] = in[d];
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

Status infer_unsqueeze(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 2, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axes", AttrType::kInts}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  const Shape& in = v.input(0)->shape;
  bool present;
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> axes, axes_param(v, &present));
  if (!present) return InvalidModel(cat(v.where(), "'axes' is required (attribute or input 1)"));
  const size_t out_rank = static_cast<size_t>(in.rank) + axes.size();
  if (out_rank > static_cast<size_t>(kMaxRank))
    return Unsupported(cat(v.where(), "output rank ", out_rank, " exceeds the maximum of ", kMaxRank));
  std::array<bool, kMaxRank> added{};
  for (size_t i = 0; i < axes.size(); ++i) {
    SYNET_RETURN_IF_ERROR(mark_axis(v, axes[i], static_cast<int>(out_rank), cat("axes[", i, "]"), added).status());
  }
  Shape out;
  out.rank = static_cast<int>(out_rank);
  int src = 0;
  for (int d = 0; d < out.rank; ++d) out[d] = added[static_cast<size_t>(d)] ? 1 : in[src++];
  set_output(v, 0, v.input(0)->dtype, out);
  return {};
}

// ---- Identity ----

Status infer_identity(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "input"));
  set_output(v, 0, v.input(0)->dtype, v.input(0)->shape);
  return {};
}

Status (*view_infer(OpType op))(const NodeView&) {
  switch (op) {
    case OpType::kReshape: return infer_reshape;
    case OpType::kFlatten: return infer_flatten;
    case OpType::kSqueeze: return infer_squeeze;
    case OpType::kUnsqueeze: return infer_unsqueeze;
    default: return infer_identity;
  }
}

Status infer_view(const NodeView& v) { return view_infer(v.node.op)(v); }

Expected<std::unique_ptr<Kernel>> create_view(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, view_infer(v.node.op)));
  return make_kernel<ViewKernel>(v.input(0)->nbytes());
}

}  // namespace

OpDef view_def(OpType op) { return OpDef{op, infer_view, create_view, nullptr, true, true}; }

}  // namespace synet::tensor
