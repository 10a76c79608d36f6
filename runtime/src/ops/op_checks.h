// Validation helpers shared by every op family (compute, tensor). Every check
// returns a Status whose message starts with NodeView::where() and names the
// attribute or input and the offending value, so a user can fix the model.
// Family-specific checks (dtype policies, broadcasting, ...) live next to the
// family in ops/compute/compute_common.h and ops/tensor/tensor_common.h.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string_view>
#include <utility>
#include <vector>

#include "ops/op_def.h"

namespace synet::ops {

struct AttrSpec {
  std::string_view name;
  AttrType type;
};

// Upper bound on element counts derived from model data; keeps every later
// product of dims (and byte sizes) far from int64 overflow.
constexpr int64_t kMaxElems = int64_t{1} << 40;

// Input/output counts; inputs past the actual count are treated as absent.
// Every output slot the node has must be present.
Status check_arity(const NodeView& v, size_t min_in, size_t max_in, size_t min_out, size_t max_out);
// Unknown attribute -> Unsupported; known attribute of the wrong type -> InvalidModel.
Status check_attrs(const NodeView& v, std::initializer_list<AttrSpec> allowed);
// Rank and dims sanity for a shape taken or computed from model data.
Status check_shape(const NodeView& v, const Shape& s, std::string_view what);
// Maps axis in [-rank, rank) onto [0, rank).
Expected<int> normalize_axis(const NodeView& v, int64_t axis, int rank, std::string_view what);
// normalize_axis() for one entry of an 'axes' list, which must not name an
// axis twice: `seen` (indexed by normalized axis) records the ones so far.
Expected<int> mark_axis(const NodeView& v, int64_t axis, int rank, std::string_view what, std::span<bool> seen);
// Input i is a constant of rank 0 or 1 with one of the `allowed` dtypes, a
// sane shape and data; the building block of const_ints() / const_floats().
Expected<const TensorInfo*> const_vector(const NodeView& v, size_t i, std::string_view what,
                                         std::initializer_list<DType> allowed);
// Constant int64/int32 tensor of rank 0 or 1, read into int64.
Expected<std::vector<int64_t>> const_ints(const NodeView& v, size_t i, std::string_view what);
void set_output(const NodeView& v, size_t i, DType dtype, const Shape& shape);

// Kernel creation helper: wraps a concrete kernel into the Expected type.
template <class K, class... Args>
Expected<std::unique_ptr<Kernel>> make_kernel(Args&&... args) {
  return std::unique_ptr<Kernel>(std::make_unique<K>(std::forward<Args>(args)...));
}

// Saturating conversions for macs(): a bad model must not overflow.
uint64_t mul_macs(std::initializer_list<int64_t> factors);
uint64_t output_numel_macs(const NodeView& v);  // output 0's element count

}  // namespace synet::ops
