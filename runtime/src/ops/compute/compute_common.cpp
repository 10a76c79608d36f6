#include "ops/compute/compute_common.h"

#include <cstring>

#include "str_cat.h"

namespace synet::compute {

namespace {
Status check_present_input(const NodeView& v, size_t i, std::string_view what, DType want = DType::kFloat32) {
  const TensorInfo* t = v.input(i);
  if (t->dtype != want)
    return Unsupported(cat(v.where(), "input ", i, " (", what, ") '", t->name, "' has dtype ", dtype_name(t->dtype),
                           "; only ", dtype_name(want), " is supported"));
  SYNET_RETURN_IF_ERROR(check_shape(v, t->shape, cat("input ", i, " (", what, ") '", t->name, "'")));
  if (t->is_constant() && t->data == nullptr && t->nbytes() > 0)
    return InvalidModel(cat(v.where(), "constant input ", i, " (", what, ") '", t->name, "' has no data"));
  return {};
}
}  // namespace

Status require_float(const NodeView& v, size_t i, std::string_view what) {
  if (v.input(i) == nullptr) return InvalidModel(cat(v.where(), "required input ", i, " (", what, ") is missing"));
  return check_present_input(v, i, what);
}

Status optional_float(const NodeView& v, size_t i, std::string_view what) {
  if (v.input(i) == nullptr) return {};
  return check_present_input(v, i, what);
}

Status require_input(const NodeView& v, size_t i, std::string_view what, DType dtype) {
  if (v.input(i) == nullptr) return InvalidModel(cat(v.where(), "required input ", i, " (", what, ") is missing"));
  return check_present_input(v, i, what, dtype);
}

Status optional_input(const NodeView& v, size_t i, std::string_view what, DType dtype) {
  if (v.input(i) == nullptr) return {};
  return check_present_input(v, i, what, dtype);
}

Status check_rank(const NodeView& v, size_t i, std::string_view what, int min_rank, int max_rank) {
  const TensorInfo* t = v.input(i);
  if (t->shape.rank < min_rank || t->shape.rank > max_rank) {
    std::string want = min_rank == max_rank ? cat(min_rank) : cat(min_rank, "..", max_rank);
    return Unsupported(cat(v.where(), "input ", i, " (", what, ") '", t->name, "' has shape ", t->shape.to_string(),
                           " (rank ", t->shape.rank, "); supported rank: ", want));
  }
  return {};
}

Expected<std::vector<float>> const_floats(const NodeView& v, size_t i, std::string_view what) {
  SYNET_ASSIGN_OR_RETURN(const TensorInfo* t, ops::const_vector(v, i, what, {DType::kFloat32}));
  std::vector<float> out(static_cast<size_t>(t->shape.numel()));
  if (!out.empty()) std::memcpy(out.data(), t->data, out.size() * sizeof(float));
  return out;
}

Status reject_extra_outputs(const NodeView& v, size_t supported, std::string_view what) {
  for (size_t i = supported; i < v.outputs.size(); ++i)
    if (v.outputs[i] != nullptr)
      return Unsupported(cat(v.where(), "output ", i, " (", what, ") is not supported; remove it from the model"));
  return {};
}

}  // namespace synet::compute
