// Dispatch and the portable (1-lane) build of depthwise_conv_impl.h.
#include "common/depthwise_conv.h"

#include "common/depthwise_conv_impl.h"

namespace synet {

const DepthwiseKernelSet& depthwise_conv_kernels_portable() {
  static const DepthwiseKernelSet k{depthwise_impl, depthwise_flat, "dwconv_f32__portable"};
  return k;
}

bool depthwise_flat_applies(const ConvParams& p) {
  return p.stride_h == 1 && p.stride_w == 1 && p.out_w == p.in_w;
}

void depthwise_column_masks(const ConvParams& p, float* masks) {
  const int64_t plane = p.out_h * p.out_w;
  for (int64_t kw = 0; kw < p.kernel_w; ++kw)
    for (int64_t o = 0; o < plane; ++o) {
      const int64_t ix = o % p.out_w + kw * p.dilation_w - p.pad_left;
      masks[kw * plane + o] = ix >= 0 && ix < p.in_w ? 1.f : 0.f;
    }
}

const DepthwiseKernelSet& depthwise_conv_kernels(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return depthwise_conv_kernels_avx512();
    case IsaLevel::kAvx2: return depthwise_conv_kernels_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return depthwise_conv_kernels_neon();
#endif
    default: return depthwise_conv_kernels_portable();
  }
}

}  // namespace synet
