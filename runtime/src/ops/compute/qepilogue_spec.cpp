#include "ops/compute/qepilogue_spec.h"

#include <cmath>
#include <string>

#include "ops/compute/compute_common.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

Status check_range(const NodeView& v, const char* attr, int64_t value, int64_t lo, int64_t hi) {
  if (value < lo || value > hi)
    return InvalidModel(cat(v.where(), "attribute '", attr, "' = ", value, " must be in [", lo, ", ", hi, "]"));
  return {};
}

}  // namespace

// One list for both forms of the check below.
#define SYNET_REQUANT_ATTRS                                                                             \
  {"x_zero_point", AttrType::kInt}, {"output", AttrType::kString}, {"y_zero_point", AttrType::kInt},    \
      {"y_min", AttrType::kInt}, {"y_max", AttrType::kInt}, {"residual_zero_point", AttrType::kInt},    \
      {"residual_scale", AttrType::kFloat}, {"relu", AttrType::kInt}

Status check_quant_attrs(const NodeView& v, bool conv_window) {
  if (!conv_window) return check_attrs(v, {SYNET_REQUANT_ATTRS});
  return check_attrs(v, {{"auto_pad", AttrType::kString},
                         {"dilations", AttrType::kInts},
                         {"group", AttrType::kInt},
                         {"kernel_shape", AttrType::kInts},
                         {"pads", AttrType::kInts},
                         {"strides", AttrType::kInts},
                         SYNET_REQUANT_ATTRS});
}

#undef SYNET_REQUANT_ATTRS

Status check_quant_inputs(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "X", DType::kUint8));
  SYNET_RETURN_IF_ERROR(require_input(v, 1, "W", DType::kInt8));
  SYNET_RETURN_IF_ERROR(require_float(v, 2, "scale"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 3, "B"));
  SYNET_RETURN_IF_ERROR(optional_input(v, 4, "residual", DType::kUint8));
  for (size_t i : {size_t{1}, size_t{2}, size_t{3}}) {
    const TensorInfo* t = v.input(i);
    if (t != nullptr && (!t->is_constant() || t->data == nullptr))
      return Unsupported(cat(v.where(), "input ", i, " '", t->name, "' must be a constant (packed at load time)"));
  }
  return {};
}

Expected<QEpilogueSpec> parse_requant(const NodeView& v, int64_t channels, const Shape& out) {
  for (size_t i : {size_t{2}, size_t{3}}) {
    const TensorInfo* t = v.input(i);
    if (t != nullptr && (t->shape.rank != 1 || t->shape[0] != channels))
      return InvalidModel(cat(v.where(), "input ", i, " '", t->name, "' has shape ", t->shape.to_string(),
                              "; expected [", channels, "]"));
  }
  const float* scale = v.input(2)->as<float>();
  for (int64_t m = 0; m < channels; ++m)
    if (!std::isfinite(scale[m])) return InvalidModel(cat(v.where(), "scale[", m, "] = ", scale[m], " is not finite"));
  QEpilogueSpec s;
  s.x_zp = static_cast<int32_t>(v.node.attr_int("x_zero_point", 0));
  SYNET_RETURN_IF_ERROR(check_range(v, "x_zero_point", s.x_zp, 0, 255));
  const std::string out_type = v.node.attr_string("output", "uint8");
  if (out_type != "uint8" && out_type != "float32")
    return InvalidModel(cat(v.where(), "attribute 'output' = '", out_type, "' must be 'uint8' or 'float32'"));
  s.float_out = out_type == "float32";
  QgemmEpilogue& ep = s.ep;
  ep.out = s.float_out ? QOutType::kF32 : QOutType::kU8;
  ep.relu = v.node.attr_int("relu", 0) != 0;
  ep.out_zp = static_cast<int32_t>(v.node.attr_int("y_zero_point", 0));
  ep.out_min = static_cast<int32_t>(v.node.attr_int("y_min", 0));
  ep.out_max = static_cast<int32_t>(v.node.attr_int("y_max", 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_zero_point", ep.out_zp, 0, 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_min", ep.out_min, 0, 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_max", ep.out_max, ep.out_min, 255));
  if (v.input(4) != nullptr) {
    if (s.float_out) return Unsupported(cat(v.where(), "a residual needs output = 'uint8'"));
    if (v.input(4)->shape != out)
      return InvalidModel(cat(v.where(), "residual '", v.input(4)->name, "' has shape ", v.input(4)->shape.to_string(),
                              "; it must equal the output shape ", out.to_string()));
    ep.res_zp = static_cast<int32_t>(v.node.attr_int("residual_zero_point", 0));
    ep.res_scale = v.node.attr_float("residual_scale", 0.f);
    SYNET_RETURN_IF_ERROR(check_range(v, "residual_zero_point", ep.res_zp, 0, 255));
    if (!std::isfinite(ep.res_scale))
      return InvalidModel(cat(v.where(), "attribute 'residual_scale' = ", ep.res_scale, " is not finite"));
  }
  return s;
}

}  // namespace synet::compute
