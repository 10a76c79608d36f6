// The stem convolution built with this directory's ISA flags.
#include "common/stem_conv_impl.h"

namespace synet {

const StemConvKernelSet& stem_conv_kernels_avx512() {
  static const StemConvKernelSet k{stem_conv_row, kR, kL, "stemconv_f32__avx512"};
  return k;
}

}  // namespace synet
