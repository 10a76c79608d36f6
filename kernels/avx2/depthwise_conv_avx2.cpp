// Depthwise convolution built with this directory's ISA flags.
#include "common/depthwise_conv_impl.h"

namespace synet {

const DepthwiseKernelSet& depthwise_conv_kernels_avx2() {
  static const DepthwiseKernelSet k{depthwise_impl, depthwise_flat, "dwconv_f32__avx2"};
  return k;
}

}  // namespace synet
