// Validation helpers shared by the compute-op definitions. Every check returns
// a Status whose message starts with NodeView::where() and names the
// attribute or input and the offending value, so a user can fix the model.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "ops/op_def.h"

namespace synet::compute {

struct AttrSpec {
  std::string_view name;
  AttrType type;
};

// Upper bound on element counts derived from model data; keeps every later
// product of dims (and byte sizes) far from int64 overflow.
constexpr int64_t kMaxElems = int64_t{1} << 40;

Status check_arity(const NodeView& v, size_t min_in, size_t max_in, size_t min_out, size_t max_out);
// Unknown attribute -> Unsupported; known attribute of the wrong type -> InvalidModel.
Status check_attrs(const NodeView& v, std::initializer_list<AttrSpec> allowed);
// Input i is present, float32, with a sane shape (and data if constant).
Status require_float(const NodeView& v, size_t i, std::string_view what);
// Like require_float, but the input may be absent.
Status optional_float(const NodeView& v, size_t i, std::string_view what);
Status check_shape(const NodeView& v, const Shape& s, std::string_view what);
Status check_rank(const NodeView& v, size_t i, std::string_view what, int min_rank, int max_rank);
// Maps axis in [-rank, rank) onto [0, rank).
Expected<int> normalize_axis(const NodeView& v, int64_t axis, int rank, std::string_view what);
// Constant int64/int32 tensor of rank 0 or 1, read into int64.
Expected<std::vector<int64_t>> const_ints(const NodeView& v, size_t i, std::string_view what);
// Constant float32 tensor of rank 0 or 1.
Expected<std::vector<float>> const_floats(const NodeView& v, size_t i, std::string_view what);
void set_output(const NodeView& v, size_t i, DType dtype, const Shape& shape);
// Optional outputs we cannot produce (e.g. MaxPool's Indices) must be absent.
Status reject_extra_outputs(const NodeView& v, size_t supported, std::string_view what);

template <class K, class... Args>
Expected<std::unique_ptr<Kernel>> make_kernel(Args&&... args) {
  return std::unique_ptr<Kernel>(std::make_unique<K>(std::forward<Args>(args)...));
}

// Saturating conversions for macs(): a bad model must not overflow.
uint64_t mul_macs(std::initializer_list<int64_t> factors);
uint64_t output_numel_macs(const NodeView& v);

}  // namespace synet::compute
