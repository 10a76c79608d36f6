#include "ops/tensor/tensor_common.h"

#include <algorithm>
#include <limits>

#include "str_cat.h"

namespace synet::tensor {

namespace {
const char* attr_type_name(AttrType t) {
  switch (t) {
    case AttrType::kInt: return "int";
    case AttrType::kFloat: return "float";
    case AttrType::kString: return "string";
    case AttrType::kInts: return "ints";
    case AttrType::kFloats: return "floats";
  }
  return "unknown";
}
}  // namespace

Status check_arity(const NodeView& v, size_t min_in, size_t max_in, size_t min_out, size_t max_out) {
  if (v.num_inputs() < min_in || v.num_inputs() > max_in)
    return InvalidModel(cat(v.where(), "expects ", min_in, "..", max_in, " inputs, got ", v.num_inputs()));
  if (v.outputs.size() < min_out || v.outputs.size() > max_out)
    return InvalidModel(cat(v.where(), "expects ", min_out, "..", max_out, " outputs, got ", v.outputs.size()));
  for (size_t i = 0; i < v.outputs.size(); ++i)
    if (v.outputs[i] == nullptr) return InvalidModel(cat(v.where(), "output ", i, " is missing"));
  return {};
}

Status check_attrs(const NodeView& v, std::initializer_list<AttrSpec> allowed) {
  for (const Attribute& a : v.node.attrs) {
    const AttrSpec* spec = nullptr;
    for (const AttrSpec& s : allowed)
      if (s.name == a.name) spec = &s;
    if (spec == nullptr) return Unsupported(cat(v.where(), "attribute '", a.name, "' is not supported"));
    if (spec->type != a.type)
      return InvalidModel(cat(v.where(), "attribute '", a.name, "' must be of type ", attr_type_name(spec->type),
                              ", got ", attr_type_name(a.type)));
  }
  return {};
}

Status check_shape(const NodeView& v, const Shape& s, std::string_view what) {
  if (s.rank < 0 || s.rank > kMaxRank)
    return InvalidModel(cat(v.where(), what, " has rank ", s.rank, "; supported ranks are 0..", kMaxRank));
  // Keep every element count and byte size representable, so no later product overflows.
  constexpr int64_t kMaxElems = int64_t{1} << 40;
  int64_t n = 1;
  for (int d = 0; d < s.rank; ++d) {
    if (s[d] < 0) return InvalidModel(cat(v.where(), what, " has negative dimension ", s[d], " at axis ", d));
    if (s[d] > kMaxElems) return InvalidModel(cat(v.where(), what, " dimension ", d, " = ", s[d], " is too large"));
    n *= s[d] == 0 ? 1 : s[d];
    if (n > kMaxElems) return InvalidModel(cat(v.where(), what, " shape ", s.to_string(), " is too large"));
  }
  return {};
}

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

Expected<std::vector<int64_t>> const_ints(const NodeView& v, size_t i, std::string_view what) {
  SYNET_RETURN_IF_ERROR(check_dtype(v, i, what, {DType::kInt64, DType::kInt32}));
  const TensorInfo& t = *v.input(i);
  if (!t.is_constant())
    return Unsupported(cat(v.where(), "input ", i, " (", what, ") '", t.name,
                           "' must be a constant; fold it offline (the importer's constant folding) first"));
  if (t.shape.rank > 1)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") must be 1-D, got shape ", t.shape.to_string()));
  std::vector<int64_t> out(static_cast<size_t>(t.shape.numel()));
  for (size_t k = 0; k < out.size(); ++k)
    out[k] = t.dtype == DType::kInt64 ? t.as<int64_t>()[k] : t.as<int32_t>()[k];
  return out;
}

Expected<int> normalize_axis(const NodeView& v, int64_t axis, int rank, std::string_view what) {
  if (axis < -rank || axis >= rank || (rank == 0))
    return InvalidModel(cat(v.where(), what, " = ", axis, " is out of range for rank ", rank, " (valid: ",
                            -rank, "..", rank - 1, ")"));
  return static_cast<int>(axis < 0 ? axis + rank : axis);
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

void set_output(const NodeView& v, size_t i, DType dtype, const Shape& shape) {
  v.outputs[i]->dtype = dtype;
  v.outputs[i]->shape = shape;
}

bool is_float_or_int(DType t) { return t == DType::kFloat32 || t == DType::kInt64 || t == DType::kInt32; }

uint64_t numel_macs(const NodeView& v) {
  if (v.outputs.empty() || v.outputs[0] == nullptr) return 0;
  return static_cast<uint64_t>(v.outputs[0]->shape.numel());
}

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
