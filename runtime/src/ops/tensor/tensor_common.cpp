#include "ops/tensor/tensor_common.h"

#include <algorithm>

#include "str_cat.h"

namespace synet::tensor {

Status require_input(const NodeView& v, size_t i, std::string_view what) {
  const TensorInfo* t = v.input(i);
  if (t == nullptr) return InvalidModel(cat(v.where(), "required input ", i, " (", what, ") is missing"));
  if (dtype_size(t->dtype) == 0)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") '", t->name, "' has undefined dtype"));
  SYNET_RETURN_IF_ERROR(check_shape(v, t->shape, cat("input ", i, " (", what, ") '", t->name, "'")));
  if (t->is_constant() && t->data == nullptr && t->nbytes() > 0)
    return InvalidModel(cat(v.where(), "constant input ", i, " (", what, ") '", t->name, "' has no data"));
  return {};
}

Status check_dtype(const NodeView& v, size_t i, std::string_view what, std::initializer_list<DType> allowed) {
  SYNET_RETURN_IF_ERROR(require_input(v, i, what));
  DType t = v.input(i)->dtype;
  for (DType a : allowed)
    if (a == t) return {};
  std::string list;
  for (DType a : allowed) list += cat(list.empty() ? "" : ", ", dtype_name(a));
  return Unsupported(cat(v.where(), "input ", i, " (", what, ") has dtype ", dtype_name(t), "; supported: ", list));
}

Status broadcast_shapes(const NodeView& v, std::initializer_list<const Shape*> shapes, Shape* out) {
  Shape r;
  for (const Shape* s : shapes) r.rank = std::max(r.rank, s->rank);
  for (int d = 0; d < r.rank; ++d) r[d] = 1;
  for (const Shape* s : shapes) {
    int off = r.rank - s->rank;
    for (int d = 0; d < s->rank; ++d) {
      int64_t a = r[off + d], b = (*s)[d];
      if (a == b || b == 1) continue;
      if (a == 1) {
        r[off + d] = b;
        continue;
      }
      std::string all;
      for (const Shape* x : shapes) all += cat(all.empty() ? "" : " vs ", x->to_string());
      return InvalidModel(cat(v.where(), "shapes ", all, " cannot be broadcast (dimension ", b, " vs ", a, ")"));
    }
  }
  *out = r;
  return {};
}

Expected<Shape> shape_from_ints(const NodeView& v, std::span<const int64_t> dims, std::string_view what) {
  if (dims.size() > static_cast<size_t>(kMaxRank))
    return Unsupported(cat(v.where(), what, " has rank ", dims.size(), "; at most ", kMaxRank, " is supported"));
  Shape s;
  s.rank = static_cast<int>(dims.size());
  for (size_t i = 0; i < dims.size(); ++i) s.dims[i] = dims[i];
  SYNET_RETURN_IF_ERROR(check_shape(v, s, what));
  return s;
}

bool is_float_or_int(DType t) { return t == DType::kFloat32 || t == DType::kInt64 || t == DType::kInt32; }

Status revalidate(const NodeView& v, Status (*infer)(const NodeView&)) {
  std::vector<TensorInfo> scratch(v.outputs.size());
  std::vector<TensorInfo*> ptrs(v.outputs.size());
  for (size_t i = 0; i < v.outputs.size(); ++i) {
    if (v.outputs[i] == nullptr) return InvalidModel(cat(v.where(), "output ", i, " is missing"));
    scratch[i].name = v.outputs[i]->name;
    ptrs[i] = &scratch[i];
  }
  NodeView copy{v.node, v.inputs, std::span<TensorInfo* const>(ptrs.data(), ptrs.size())};
  SYNET_RETURN_IF_ERROR(infer(copy));
  for (size_t i = 0; i < v.outputs.size(); ++i) {
    const TensorInfo& want = scratch[i];
    const TensorInfo& got = *v.outputs[i];
    if (want.dtype != got.dtype || want.shape != got.shape)
      return InvalidModel(cat(v.where(), "output ", i, " '", got.name, "' is ", dtype_name(got.dtype), " ",
                              got.shape.to_string(), " but the op produces ", dtype_name(want.dtype), " ",
                              want.shape.to_string()));
  }
  return {};
}

}  // namespace synet::tensor
