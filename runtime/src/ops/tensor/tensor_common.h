// Validation helpers shared by the tensor-op definitions. Every check returns
// a Status whose message starts with NodeView::where() so a user can find the
// offending node, attribute and value in the model.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <memory>
#include <span>
#include <string_view>
#include <vector>

#include "ops/op_def.h"

namespace synet::tensor {

struct AttrSpec {
  std::string_view name;
  AttrType type;
};

// Input/output counts; inputs past the actual count are treated as absent.
Status check_arity(const NodeView& v, size_t min_in, size_t max_in, size_t min_out, size_t max_out);
// Rejects attributes not in `allowed` (Unsupported) and ones of the wrong type (InvalidModel).
Status check_attrs(const NodeView& v, std::initializer_list<AttrSpec> allowed);
// Input i is present, has a defined dtype and a valid (non-negative) shape.
Status require_input(const NodeView& v, size_t i, std::string_view what);
Status check_dtype(const NodeView& v, size_t i, std::string_view what, std::initializer_list<DType> allowed);
// Constant int64/int32 tensor of rank 0 or 1, read into int64.
Expected<std::vector<int64_t>> const_ints(const NodeView& v, size_t i, std::string_view what);
// Maps axis in [-rank, rank) onto [0, rank).
Expected<int> normalize_axis(const NodeView& v, int64_t axis, int rank, std::string_view what);
// Numpy multidirectional broadcast of `shapes` into *out.
Status broadcast_shapes(const NodeView& v, std::initializer_list<const Shape*> shapes, Shape* out);
// Rank and dims sanity for a shape computed from model data.
Status check_shape(const NodeView& v, const Shape& s, std::string_view what);
// Shape from model-supplied dims (rank <= kMaxRank, dims >= 0).
Expected<Shape> shape_from_ints(const NodeView& v, std::span<const int64_t> dims, std::string_view what);
void set_output(const NodeView& v, size_t i, DType dtype, const Shape& shape);
bool is_float_or_int(DType t);  // float32, int64, int32

// Kernel creation helper: wraps a concrete kernel into the Expected type.
template <class K, class... Args>
Expected<std::unique_ptr<Kernel>> make_kernel(Args&&... args) {
  return std::unique_ptr<Kernel>(std::make_unique<K>(std::forward<Args>(args)...));
}

uint64_t numel_macs(const NodeView& v);  // output 0's element count

// create() runs this first: re-runs infer on scratch copies of the outputs and
// checks they match the given output descriptions, so a kernel is never built
// for a node infer() would reject or for outputs of another shape.
Status revalidate(const NodeView& v, Status (*infer)(const NodeView&));

}  // namespace synet::tensor
