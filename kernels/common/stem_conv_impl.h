// The stem convolution's row kernel (stem_conv.h), written once over VecF and
// compiled per kernel set (anonymous namespace: see vec.h).
//
// Register tile: kR output channels x up to 3 vectors of output pixels
// (AVX-512 and NEON: 8 x 3 = 24 accumulators of 32 registers; AVX2: 4 x 3 of
// 16), started at the bias. Each output sums its taps in k order whatever
// the tile, so the result does not depend on the tile or on which thread
// computes the row.
#pragma once

#include <algorithm>

#include "common/stem_conv.h"
#include "common/vec.h"
#include "common/vec_activation.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kL = VecF::kLanes;
#if defined(SYNET_VEC_AVX2)
constexpr int kR = 4;
#else
constexpr int kR = 8;
#endif
constexpr int kMaxVectors = 3;

// Output channels [oc0, oc0 + kR) x pixels [ox0, ox0 + NV * kL) of row oy
// (the last vector holding `last` pixels).
template <int NV>
inline void stem_tile(const StemConvRow& a, int64_t oy, int64_t oc0, int64_t ox0, int last) {
  VecF acc[kR][NV];
  for (int r = 0; r < kR; ++r) {
    const VecF b = VecF::set1(a.bias != nullptr ? a.bias[oc0 + r] : 0.f);
    for (int j = 0; j < NV; ++j) acc[r][j] = b;
  }
  const float* x = a.xs + oy * a.stride_h * a.pws + ox0;
  const float* w = a.w + oc0 * a.k;  // this block's [K][kR]
  for (int64_t k = 0; k < a.k; ++k, w += kR) {
    const float* xk = x + a.off[k];
    VecF xv[NV];
    for (int j = 0; j < NV; ++j) xv[j] = VecF::load(xk + j * kL);
    for (int r = 0; r < kR; ++r) {
      const VecF wv = VecF::set1(w[r]);
      for (int j = 0; j < NV; ++j) acc[r][j] = fmadd(wv, xv[j], acc[r][j]);
    }
  }
  for (int r = 0; r < kR; ++r) {
    const int64_t at = (oc0 + r) * a.out_plane + oy * a.out_w + ox0;
    for (int j = 0; j < NV; ++j) {
      const int n = j + 1 < NV ? kL : last;
      VecF v = acc[r][j];
      if (a.residual != nullptr)
        v = v + (n == kL ? VecF::load(a.residual + at + j * kL) : VecF::load_n(a.residual + at + j * kL, n));
      v = conv_activate(v, a.act, a.clip_min, a.clip_max);
      if (n == kL) {
        v.store(a.y + at + j * kL);
      } else {
        v.store_n(a.y + at + j * kL, n);
      }
    }
  }
}

// A row's vectors go in tiles of 3, but 4 left are two of 2: a 1-vector
// tile does as many broadcasts as FMAs (resnet50's 112-pixel rows are 7
// vectors on AVX-512: 3 + 2 + 2, not 3 + 3 + 1).
void stem_conv_row(const StemConvRow& a, int64_t oy) {
  const int64_t total = (a.out_w + kL - 1) / kL;
  for (int64_t oc0 = 0; oc0 < a.out_c; oc0 += kR)
    for (int64_t v0 = 0; v0 < total;) {
      const int64_t left = total - v0;
      const int vectors = static_cast<int>(left == 4 ? 2 : std::min<int64_t>(left, kMaxVectors));
      const int64_t ox0 = v0 * kL;
      const int last = static_cast<int>(std::min<int64_t>(kL, a.out_w - (ox0 + (vectors - 1) * kL)));
      switch (vectors) {
        case 1: stem_tile<1>(a, oy, oc0, ox0, last); break;
        case 2: stem_tile<2>(a, oy, oc0, ox0, last); break;
        default: stem_tile<3>(a, oy, oc0, ox0, last); break;
      }
      v0 += vectors;
    }
}

}  // namespace
}  // namespace synet
