// Dispatch and the portable (1-lane) build of stem_conv_impl.h.
#include "common/stem_conv.h"

#include "common/stem_conv_impl.h"

namespace synet {

const StemConvKernelSet& stem_conv_kernels_portable() {
  static const StemConvKernelSet k{stem_conv_row, kR, kL, "stemconv_f32__portable"};
  return k;
}

const StemConvKernelSet& stem_conv_kernels(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return stem_conv_kernels_avx512();
    case IsaLevel::kAvx2: return stem_conv_kernels_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return stem_conv_kernels_neon();
#endif
    default: return stem_conv_kernels_portable();
  }
}

}  // namespace synet
