// Depthwise 2-D convolution (group == in_c == out_c), NCHW: every channel is
// its own small filter, so there is no reduction to block for a GEMM; the
// work is memory-bound and vectorised along the output row (stride 1; other
// strides use the same loop shape with scalar loads).
#pragma once

#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/conv_ref.h"

namespace synet {

// Channels [c0, c1) of image-plane block x [c][in_h][in_w] -> y [c][out_h][out_w].
// w [c][kh*kw]; bias [c] or null; residual like y or null; then p.activation.
using DepthwiseFn = void (*)(const ConvParams& p, const float* x, const float* w, const float* bias,
                             const float* residual, float* y, int64_t c0, int64_t c1);

// The flat-plane variant for stride 1 and out_w == in_w (see
// depthwise_flat_applies); masks from depthwise_column_masks.
using DepthwiseFlatFn = void (*)(const ConvParams& p, const float* x, const float* w, const float* bias,
                                 const float* residual, float* y, int64_t c0, int64_t c1, const float* masks);

struct DepthwiseKernelSet {
  DepthwiseFn fn = nullptr;
  DepthwiseFlatFn flat = nullptr;
  const char* name = "";
};

bool depthwise_flat_applies(const ConvParams& p);
// kernel_w x (out_h*out_w) floats: 1 where tap kw of output pixel o lands
// inside its input row, else 0.
void depthwise_column_masks(const ConvParams& p, float* masks);

const DepthwiseKernelSet& depthwise_conv_kernels(IsaLevel isa);
const DepthwiseKernelSet& depthwise_conv_kernels_portable();
#if defined(SYNET_HAVE_X86_KERNELS)
const DepthwiseKernelSet& depthwise_conv_kernels_avx2();
const DepthwiseKernelSet& depthwise_conv_kernels_avx512();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const DepthwiseKernelSet& depthwise_conv_kernels_neon();
#endif

}  // namespace synet
