// Window geometry shared by Conv and the pooling ops: reads kernel-relative
// attributes (strides, dilations, pads, auto_pad, ceil_mode) of a 2-D
// NCHW op, validates them, and resolves explicit begin/end pads and the
// output size per spatial axis.
#pragma once

#include <cstdint>

#include "ops/op_def.h"
#include "ref/conv_ref.h"

namespace synet::compute {

struct Window2D {
  int64_t kernel[2] = {1, 1};
  int64_t stride[2] = {1, 1};
  int64_t dilation[2] = {1, 1};
  int64_t pad_begin[2] = {0, 0};
  int64_t pad_end[2] = {0, 0};
  int64_t out[2] = {1, 1};
};

struct WindowOptions {
  bool allow_ceil_mode = false;  // pools only
  bool allow_dilations = true;
  // Pools: every window must overlap real input, so a pad may not reach a
  // full kernel extent (ONNX/PyTorch reject that too).
  bool pads_smaller_than_kernel = false;
};

// `kernel` holds the already validated kernel extents (from the weight shape
// or kernel_shape); `in_h`/`in_w` the input's spatial size.
Status resolve_window(const NodeView& v, int64_t in_h, int64_t in_w, const int64_t kernel[2],
                      const WindowOptions& opts, Window2D* out);

// Reads a 2-element ints attribute (kernel_shape, strides, dilations) that
// must be positive; `fallback` when absent.
Status read_pair(const NodeView& v, const char* attr, int64_t fallback, int64_t out[2]);

// The geometry of a 2-D convolution node (input 0 NCHW, input 1 the weight
// [M, C/group, kH, kW]) from its shapes and window attributes: channels,
// group, kernel, stride, dilation, padding and the output size, all checked.
// Shared by Conv (float) and QConv (int8); dtypes are each op's own check.
Expected<ConvParams> parse_conv_geometry(const NodeView& v);

}  // namespace synet::compute
