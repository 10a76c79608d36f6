// Filter transform, tile list, dispatch, and the portable (1-lane) build of
// the transforms in winograd_f23_impl.h.
#include "common/winograd_f23.h"

#include "common/winograd_f23_impl.h"

namespace synet {

const Wino23Transforms& winograd_f23_transforms_portable() {
  static const Wino23Transforms t{wino23_input, wino23_output, "winograd_f23__portable"};
  return t;
}

const Wino23Transforms& winograd_f23_transforms(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return winograd_f23_transforms_avx512();
    case IsaLevel::kAvx2: return winograd_f23_transforms_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return winograd_f23_transforms_neon();
#endif
    default: return winograd_f23_transforms_portable();
  }
}

void winograd_f23_filter(const float* g, float* u) {
  static const double kG[4][3] = {{1, 0, 0}, {0.5, 0.5, 0.5}, {0.5, -0.5, 0.5}, {0, 0, 1}};
  double tmp[4][3];
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 3; ++j) {
      double acc = 0;
      for (int k = 0; k < 3; ++k) acc += kG[i][k] * g[k * 3 + j];
      tmp[i][j] = acc;
    }
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j) {
      double acc = 0;
      for (int k = 0; k < 3; ++k) acc += tmp[i][k] * kG[j][k];
      u[i * 4 + j] = static_cast<float>(acc);
    }
}

}  // namespace synet
