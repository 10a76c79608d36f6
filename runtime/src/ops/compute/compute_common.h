// Validation helpers shared by the compute-op definitions. Every check returns
// a Status whose message starts with NodeView::where() and names the
// attribute or input and the offending value, so a user can fix the model.
// The helpers common to all op families come from ops/op_checks.h.
#pragma once

#include <cstdint>
#include <string_view>
#include <vector>

#include "ops/op_checks.h"
#include "ops/op_def.h"

namespace synet::compute {

using ops::AttrSpec;
using ops::check_arity;
using ops::check_attrs;
using ops::check_shape;
using ops::const_ints;
using ops::kMaxElems;
using ops::make_kernel;
using ops::mark_axis;
using ops::mul_macs;
using ops::normalize_axis;
using ops::output_numel_macs;
using ops::set_output;

// Input i is present, float32, with a sane shape (and data if constant).
Status require_float(const NodeView& v, size_t i, std::string_view what);
// Like require_float, but the input may be absent.
Status optional_float(const NodeView& v, size_t i, std::string_view what);
// The same for any dtype (the INT8 ops' uint8 / int8 inputs).
Status require_input(const NodeView& v, size_t i, std::string_view what, DType dtype);
Status optional_input(const NodeView& v, size_t i, std::string_view what, DType dtype);
Status check_rank(const NodeView& v, size_t i, std::string_view what, int min_rank, int max_rank);
// Constant float32 tensor of rank 0 or 1.
Expected<std::vector<float>> const_floats(const NodeView& v, size_t i, std::string_view what);
// Optional outputs we cannot produce (e.g. MaxPool's Indices) must be absent.
Status reject_extra_outputs(const NodeView& v, size_t supported, std::string_view what);

}  // namespace synet::compute
