// The contract QConv and QLinear share (ops/compute/qconv_op.cpp,
// qlinear_op.cpp): inputs 1 W int8, 2 scale float [channels], 3 B float
// [channels] (optional), all constant (packed at load time), 4 residual
// uint8 (optional, the output's shape, uint8 output only); and the
// requantisation attributes x_zero_point, output, y_zero_point, y_min,
// y_max, relu, residual_zero_point, residual_scale. One parser, so that
// the calibrator can write both ops the same way and both reject the
// same mistakes with the same messages.
#pragma once

#include <cstdint>

#include "ops/op_def.h"
#include "ref/qgemm_ref.h"
#include "synet/status.h"

namespace synet::compute {

struct QEpilogueSpec {
  int32_t x_zp = 0;
  bool float_out = false;
  QgemmEpilogue ep;  // without pointers
};

// check_attrs with the requantisation attributes, plus the Conv window
// attributes (auto_pad, dilations, group, kernel_shape, pads, strides) for QConv.
Status check_quant_attrs(const NodeView& v, bool conv_window);

// Inputs 0 (X uint8) to 4 present with the right dtypes; 1-3 constant.
Status check_quant_inputs(const NodeView& v);

// Inputs 2-3 of [channels], finite scales, and the attributes; `out` is the
// output shape a residual must have.
Expected<QEpilogueSpec> parse_requant(const NodeView& v, int64_t channels, const Shape& out);

}  // namespace synet::compute
