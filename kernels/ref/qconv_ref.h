// Reference INT8 2-D convolution (NCHW uint8 activations with a zero point,
// OIHW int8 weights per output channel), direct loops: the ground truth for
// the QGEMM-based convolutions in kernels/common/qconv.*. Padding reads the
// input zero point (a real 0.0), so it contributes nothing to the sum.
// Accumulation and requantisation are those of ref/qgemm_ref.h, with output
// channel oc as GEMM row and pixel oy * out_w + ox as column:
//   acc[oc][pix] = sum_{c, kh, kw} W[oc][c][kh][kw] * (X[g*C/g + c][iy][ix] - in_zp)
// ep.c is the whole output [batch, out_c, out_h, out_w] (ldc = out_h * out_w,
// ep.scale / ep.bias over out_c, residual the same shape as y); p.activation
// is ignored (ReLU is the output clamp in ep).
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"
#include "ref/qgemm_ref.h"

namespace synet {

void qconv2d_ref(const ConvParams& p, const uint8_t* x, int32_t in_zp, const int8_t* w, const QgemmEpilogue& ep);

// The epilogue of image `n`: ep with c and residual moved to that image.
QgemmEpilogue qconv_image_epilogue(const ConvParams& p, const QgemmEpilogue& ep, int64_t n);

}  // namespace synet
