// Filter transform, tile list, dispatch, and the portable (1-lane) build of
// the transforms in winograd_f43_impl.h.
#include "common/winograd_f43.h"

#include "common/winograd_f43_impl.h"

namespace synet {

const WinoTransforms& winograd_f43_transforms_portable() {
  static const WinoTransforms t{wino_input, wino_output, "winograd_f43__portable"};
  return t;
}

const WinoTransforms& winograd_f43_transforms(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return winograd_f43_transforms_avx512();
    case IsaLevel::kAvx2: return winograd_f43_transforms_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return winograd_f43_transforms_neon();
#endif
    default: return winograd_f43_transforms_portable();
  }
}

void winograd_f43_filter(const float* g, float* u) {
  static const double kG[6][3] = {{1.0 / 4, 0, 0},
                                  {-1.0 / 6, -1.0 / 6, -1.0 / 6},
                                  {-1.0 / 6, 1.0 / 6, -1.0 / 6},
                                  {1.0 / 24, 1.0 / 12, 1.0 / 6},
                                  {1.0 / 24, -1.0 / 12, 1.0 / 6},
                                  {0, 0, 1}};
  double tmp[6][3];
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 3; ++j) {
      double acc = 0;
      for (int k = 0; k < 3; ++k) acc += kG[i][k] * g[k * 3 + j];
      tmp[i][j] = acc;
    }
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double acc = 0;
      for (int k = 0; k < 3; ++k) acc += tmp[i][k] * kG[j][k];
      u[i * 6 + j] = static_cast<float>(acc);
    }
}

int64_t winograd_tiles(const ConvParams& p, int tile, WinoTile* out, int64_t cap) {
  int64_t count = 0;
  for (int64_t py = 0; py < p.dilation_h && py < p.out_h; ++py) {
    const int64_t rows = (p.out_h - py + p.dilation_h - 1) / p.dilation_h;  // outputs in this phase
    for (int64_t px = 0; px < p.dilation_w && px < p.out_w; ++px) {
      const int64_t cols = (p.out_w - px + p.dilation_w - 1) / p.dilation_w;
      for (int64_t ty = 0; ty < rows; ty += tile)
        for (int64_t tx = 0; tx < cols; tx += tile) {
          if (count < cap) {
            WinoTile& t = out[count];
            t.oy = static_cast<int32_t>(py + ty * p.dilation_h);
            t.ox = static_cast<int32_t>(px + tx * p.dilation_w);
            t.iy = static_cast<int32_t>(t.oy - p.pad_top);
            t.ix = static_cast<int32_t>(t.ox - p.pad_left);
          }
          ++count;
        }
    }
  }
  return count;
}

void winograd_gather_table(const WinoGeometry& g, const WinoTile* tiles, int64_t n, int64_t ld, int alpha,
                           int32_t* idx, float* keep) {
  const int points = alpha * alpha;
  for (int64_t t = 0; t < ld; ++t)
    for (int p = 0; p < points; ++p) {
      const size_t at = static_cast<size_t>((t / 16) * points * 16 + p * 16 + t % 16);
      idx[at] = 0;
      keep[at] = 0.f;
      if (t >= n) continue;
      const int64_t y = tiles[t].iy + (p / alpha) * g.dil_h, x = tiles[t].ix + (p % alpha) * g.dil_w;
      if (y < 0 || y >= g.in_h || x < 0 || x >= g.in_w) continue;
      idx[at] = static_cast<int32_t>(y * g.in_w + x);
      keep[at] = 1.f;
    }
}

}  // namespace synet
