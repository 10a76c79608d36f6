#include "ops/op_checks.h"

#include <limits>
#include <string>

#include "str_cat.h"

namespace synet::ops {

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
    if (spec == nullptr) return Unsupported(cat(v.where(), "attribute '", a.name, "' is not supported for this op"));
    if (spec->type != a.type)
      return InvalidModel(cat(v.where(), "attribute '", a.name, "' must be of type ", attr_type_name(spec->type),
                              ", got ", attr_type_name(a.type)));
  }
  return {};
}

Status check_shape(const NodeView& v, const Shape& s, std::string_view what) {
  if (s.rank < 0 || s.rank > kMaxRank)
    return InvalidModel(cat(v.where(), what, " has rank ", s.rank, "; supported ranks are 0..", kMaxRank));
  int64_t n = 1;
  for (int d = 0; d < s.rank; ++d) {
    if (s[d] < 0) return InvalidModel(cat(v.where(), what, " has negative dimension ", s[d], " at axis ", d));
    if (s[d] > kMaxElems) return InvalidModel(cat(v.where(), what, " dimension ", d, " = ", s[d], " is too large"));
    // Checked before multiplying: two dimensions under the limit can overflow int64 together.
    const int64_t dim = s[d] == 0 ? 1 : s[d];
    if (n > kMaxElems / dim) return InvalidModel(cat(v.where(), what, " shape ", s.to_string(), " is too large"));
    n *= dim;
  }
  return {};
}

Expected<int> normalize_axis(const NodeView& v, int64_t axis, int rank, std::string_view what) {
  if (axis < -rank || axis >= rank || rank == 0)
    return InvalidModel(cat(v.where(), what, " = ", axis, " is out of range for rank ", rank, " (valid: ", -rank,
                            "..", rank - 1, ")"));
  return static_cast<int>(axis < 0 ? axis + rank : axis);
}

Expected<int> mark_axis(const NodeView& v, int64_t axis, int rank, std::string_view what, std::span<bool> seen) {
  SYNET_ASSIGN_OR_RETURN(int a, normalize_axis(v, axis, rank, what));
  if (seen[static_cast<size_t>(a)]) return InvalidModel(cat(v.where(), "axis ", axis, " appears twice in 'axes'"));
  seen[static_cast<size_t>(a)] = true;
  return a;
}

Expected<const TensorInfo*> const_vector(const NodeView& v, size_t i, std::string_view what,
                                         std::initializer_list<DType> allowed) {
  const TensorInfo* t = v.input(i);
  if (t == nullptr) return InvalidModel(cat(v.where(), "required input ", i, " (", what, ") is missing"));
  if (!t->is_constant())
    return Unsupported(cat(v.where(), "input ", i, " (", what, ") '", t->name,
                           "' must be a constant; a run-time value is not supported (fold it offline with the "
                           "importer's constant folding first)"));
  bool ok = false;
  std::string want;
  for (DType a : allowed) {
    ok = ok || a == t->dtype;
    want += cat(want.empty() ? "" : " or ", dtype_name(a));
  }
  if (!ok)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") '", t->name, "' must be ", want, ", got ",
                            dtype_name(t->dtype)));
  SYNET_RETURN_IF_ERROR(check_shape(v, t->shape, cat("input ", i, " (", what, ") '", t->name, "'")));
  if (t->shape.rank > 1)
    return InvalidModel(cat(v.where(), "input ", i, " (", what, ") must be 0-D or 1-D, got shape ",
                            t->shape.to_string()));
  if (t->shape.numel() > 0 && t->data == nullptr)
    return InvalidModel(cat(v.where(), "constant input ", i, " (", what, ") '", t->name, "' has no data"));
  return t;
}

Expected<std::vector<int64_t>> const_ints(const NodeView& v, size_t i, std::string_view what) {
  SYNET_ASSIGN_OR_RETURN(const TensorInfo* t, const_vector(v, i, what, {DType::kInt64, DType::kInt32}));
  std::vector<int64_t> out(static_cast<size_t>(t->shape.numel()));
  for (size_t k = 0; k < out.size(); ++k)
    out[k] = t->dtype == DType::kInt64 ? t->as<int64_t>()[k] : t->as<int32_t>()[k];
  return out;
}

void set_output(const NodeView& v, size_t i, DType dtype, const Shape& shape) {
  TensorInfo* t = v.outputs[i];
  t->dtype = dtype;
  t->shape = shape;
}

uint64_t mul_macs(std::initializer_list<int64_t> factors) {
  uint64_t r = 1;
  for (int64_t f : factors) {
    if (f <= 0) return 0;
    const auto u = static_cast<uint64_t>(f);
    if (r > std::numeric_limits<uint64_t>::max() / u) return std::numeric_limits<uint64_t>::max();
    r *= u;
  }
  return r;
}

uint64_t output_numel_macs(const NodeView& v) {
  if (v.outputs.empty() || v.outputs[0] == nullptr) return 0;
  const int64_t n = v.outputs[0]->shape.numel();
  return n > 0 ? static_cast<uint64_t>(n) : 0;
}

}  // namespace synet::ops
