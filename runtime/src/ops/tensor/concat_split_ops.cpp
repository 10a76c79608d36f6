// Concat and Split.
#include <vector>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/concat_split_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

// Elements of `s` before and after `axis`.
void outer_inner(const Shape& s, int axis, int64_t* outer, int64_t* inner) {
  *outer = 1;
  *inner = 1;
  for (int d = 0; d < s.rank; ++d) {
    if (d < axis) *outer *= s[d];
    if (d > axis) *inner *= s[d];
  }
}

// ---- Concat ----

Status infer_concat(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1u << 16, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}}));
  if (v.node.find_attr("axis") == nullptr) return InvalidModel(cat(v.where(), "required attribute 'axis' is missing"));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "inputs[0]"));
  const TensorInfo& first = *v.input(0);
  const int64_t raw = v.node.attr_int("axis", 0);
  SYNET_ASSIGN_OR_RETURN(int axis, normalize_axis(v, raw, first.shape.rank, "attribute 'axis'"));
  Shape out = first.shape;
  out[axis] = 0;
  for (size_t i = 0; i < v.num_inputs(); ++i) {
    SYNET_RETURN_IF_ERROR(require_input(v, i, cat("inputs[", i, "]")));
    const TensorInfo& t = *v.input(i);
    if (t.dtype != first.dtype)
      return InvalidModel(cat(v.where(), "input ", i, " '", t.name, "' has dtype ", dtype_name(t.dtype), " but input 0 is ",
                              dtype_name(first.dtype)));
    bool ok = t.shape.rank == first.shape.rank;
    for (int d = 0; ok && d < t.shape.rank; ++d) ok = d == axis || t.shape[d] == first.shape[d];
    if (!ok)
      return InvalidModel(cat(v.where(), "input ", i, " '", t.name, "' has shape ", t.shape.to_string(),
                              ", incompatible with input 0's ", first.shape.to_string(), " for concatenation on axis ",
                              raw));
    out[axis] += t.shape[axis];
  }
  SYNET_RETURN_IF_ERROR(check_shape(v, out, "output"));
  set_output(v, 0, first.dtype, out);
  return {};
}

class ConcatKernel final : public Kernel {
 public:
  explicit ConcatKernel(const NodeView& v) {
    const int64_t raw = v.node.attr_int("axis", 0);
    const Shape& s0 = v.input(0)->shape;
    const int axis = static_cast<int>(raw < 0 ? raw + s0.rank : raw);
    int64_t inner;
    outer_inner(s0, axis, &outer_, &inner);
    const size_t es = dtype_size(v.input(0)->dtype);
    for (size_t i = 0; i < v.num_inputs(); ++i) {
      part_bytes_.push_back(static_cast<size_t>(v.input(i)->shape[axis] * inner) * es);
      row_bytes_ += part_bytes_.back();
    }
    ptrs_.resize(part_bytes_.size());
  }
  const char* name() const override { return "concat_ref"; }
  Status run(const KernelArgs& args) override {
    for (size_t i = 0; i < ptrs_.size(); ++i) ptrs_[i] = args.inputs[i].data;
    ref::concat_ref(ptrs_.data(), part_bytes_.data(), static_cast<int>(ptrs_.size()), args.outputs[0].data, outer_,
                    row_bytes_, args.pool);
    return {};
  }

 private:
  int64_t outer_ = 1;
  size_t row_bytes_ = 0;
  std::vector<size_t> part_bytes_;
  std::vector<const void*> ptrs_;  // sized at create so run() does not allocate
};

Expected<std::unique_ptr<Kernel>> create_concat(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_concat));
  return make_kernel<ConcatKernel>(v);
}

// ---- Split ----

// Sizes come from the opset-13 constant input, the opset-11 attribute, the
// opset-18 num_outputs attribute (last chunk may be smaller), or an equal split
// over the outputs.
Expected<std::vector<int64_t>> split_sizes(const NodeView& v, int axis) {
  const int64_t dim = v.input(0)->shape[axis];
  const size_t n_out = v.outputs.size();
  std::vector<int64_t> sizes;
  bool explicit_sizes = false;
  if (v.input(1) != nullptr) {
    SYNET_ASSIGN_OR_RETURN(sizes, const_ints(v, 1, "split"));
    explicit_sizes = true;
  } else if (v.node.find_attr("split") != nullptr) {
    sizes = v.node.attr_ints("split");
    explicit_sizes = true;
  }
  if (explicit_sizes) {
    if (v.node.find_attr("num_outputs") != nullptr)
      return InvalidModel(cat(v.where(), "'split' and attribute 'num_outputs' cannot both be given"));
    if (sizes.size() != n_out)
      return InvalidModel(cat(v.where(), "'split' has ", sizes.size(), " entries but the node has ", n_out, " outputs"));
    int64_t sum = 0;
    for (size_t i = 0; i < sizes.size(); ++i) {
      if (sizes[i] < 0 || sizes[i] > dim)
        return InvalidModel(cat(v.where(), "'split'[", i, "] = ", sizes[i], " is invalid for dimension ", dim));
      sum += sizes[i];
    }
    if (sum != dim)
      return InvalidModel(cat(v.where(), "'split' sizes sum to ", sum, " but axis ", axis, " has dimension ", dim));
    return sizes;
  }
  if (v.node.find_attr("num_outputs") != nullptr) {
    const int64_t num = v.node.attr_int("num_outputs", 0);
    if (num != static_cast<int64_t>(n_out))
      return InvalidModel(cat(v.where(), "attribute 'num_outputs' = ", num, " but the node has ", n_out, " outputs"));
    const int64_t chunk = (dim + num - 1) / num;
    int64_t left = dim;
    for (int64_t i = 0; i < num; ++i) {
      const int64_t s = left < chunk ? left : chunk;
      sizes.push_back(s);
      left -= s;
    }
    return sizes;
  }
  if (dim % static_cast<int64_t>(n_out) != 0)
    return InvalidModel(cat(v.where(), "axis ", axis, " of dimension ", dim, " cannot be split equally into ", n_out,
                            " outputs; give 'split' sizes"));
  sizes.assign(n_out, dim / static_cast<int64_t>(n_out));
  return sizes;
}

Status infer_split(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 2, 1, 1u << 16));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"axis", AttrType::kInt}, {"split", AttrType::kInts}, {"num_outputs", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "input"));
  const Shape& in = v.input(0)->shape;
  SYNET_ASSIGN_OR_RETURN(int axis, normalize_axis(v, v.node.attr_int("axis", 0), in.rank, "attribute 'axis'"));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> sizes, split_sizes(v, axis));
  for (size_t i = 0; i < sizes.size(); ++i) {
    Shape s = in;
    s[axis] = sizes[i];
    set_output(v, i, v.input(0)->dtype, s);
  }
  return {};
}

class SplitKernel final : public Kernel {
 public:
  SplitKernel(const NodeView& v, int axis, const std::vector<int64_t>& sizes) {
    int64_t inner;
    outer_inner(v.input(0)->shape, axis, &outer_, &inner);
    const size_t es = dtype_size(v.input(0)->dtype);
    for (int64_t s : sizes) {
      part_bytes_.push_back(static_cast<size_t>(s * inner) * es);
      row_bytes_ += part_bytes_.back();
    }
    ptrs_.resize(sizes.size());
  }
  const char* name() const override { return "split_ref"; }
  Status run(const KernelArgs& args) override {
    for (size_t i = 0; i < ptrs_.size(); ++i) ptrs_[i] = args.outputs[i].data;
    ref::split_ref(args.inputs[0].data, outer_, row_bytes_, ptrs_.data(), part_bytes_.data(),
                   static_cast<int>(ptrs_.size()), args.pool);
    return {};
  }

 private:
  int64_t outer_ = 1;
  size_t row_bytes_ = 0;
  std::vector<size_t> part_bytes_;
  std::vector<void*> ptrs_;
};

Expected<std::unique_ptr<Kernel>> create_split(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_split));
  const int64_t raw = v.node.attr_int("axis", 0);
  const int axis = static_cast<int>(raw < 0 ? raw + v.input(0)->shape.rank : raw);
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> sizes, split_sizes(v, axis));
  return make_kernel<SplitKernel>(v, axis, sizes);
}

}  // namespace

OpDef concat_def() { return OpDef{OpType::kConcat, infer_concat, create_concat, nullptr, false, false}; }
OpDef split_def() { return OpDef{OpType::kSplit, infer_split, create_split, nullptr, false, false}; }

}  // namespace synet::tensor
