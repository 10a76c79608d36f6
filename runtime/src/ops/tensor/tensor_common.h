// Validation helpers shared by the tensor-op definitions. Every check returns
// a Status whose message starts with NodeView::where() so a user can find the
// offending node, attribute and value in the model. The helpers common to all
// op families come from ops/op_checks.h.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <span>
#include <string_view>
#include <vector>

#include "ops/op_checks.h"
#include "ops/op_def.h"

namespace synet::tensor {

using ops::AttrSpec;
using ops::check_arity;
using ops::check_attrs;
using ops::check_shape;
using ops::const_ints;
using ops::kMaxElems;
using ops::make_kernel;
using ops::mark_axis;
using ops::normalize_axis;
using ops::output_numel_macs;
using ops::set_output;

// Input i is present, has a defined dtype and a valid (non-negative) shape.
Status require_input(const NodeView& v, size_t i, std::string_view what);
Status check_dtype(const NodeView& v, size_t i, std::string_view what, std::initializer_list<DType> allowed);
// Numpy multidirectional broadcast of `shapes` into *out.
Status broadcast_shapes(const NodeView& v, std::initializer_list<const Shape*> shapes, Shape* out);
// Shape from model-supplied dims (rank <= kMaxRank, dims >= 0).
Expected<Shape> shape_from_ints(const NodeView& v, std::span<const int64_t> dims, std::string_view what);
bool is_float_or_int(DType t);  // float32, int64, int32

// create() runs this first: re-runs infer on scratch copies of the outputs and
// checks they match the given output descriptions, so a kernel is never built
// for a node infer() would reject or for outputs of another shape.
Status revalidate(const NodeView& v, Status (*infer)(const NodeView&));

}  // namespace synet::tensor
