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

void winograd_f23_gather_table(const WinoGeometry& g, const WinoTile* tiles, int64_t n, int64_t ld, int32_t* idx,
                               float* keep) {
  for (int64_t t = 0; t < ld; ++t)
    for (int p = 0; p < kWino23Points; ++p) {
      const size_t at = static_cast<size_t>((t / 16) * 256 + p * 16 + t % 16);
      idx[at] = 0;
      keep[at] = 0.f;
      if (t >= n) continue;
      const int64_t y = tiles[t].iy + (p / 4) * g.dil_h, x = tiles[t].ix + (p % 4) * g.dil_w;
      if (y < 0 || y >= g.in_h || x < 0 || x >= g.in_w) continue;
      idx[at] = static_cast<int32_t>(y * g.in_w + x);
      keep[at] = 1.f;
    }
}

}  // namespace synet
