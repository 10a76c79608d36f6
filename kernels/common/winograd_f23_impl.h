// Winograd F(2x2,3x3) transforms written once over VecF (kernels/common/vec.h)
// and compiled per kernel set; see winograd_f23.h for the data layout. Like
// vec.h this lives in an anonymous namespace: each per-ISA file gets its own
// copy and exports only a Wino23Transforms table.
#pragma once

#include <algorithm>

#include "common/vec.h"
#include "common/winograd_f23.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kL23 = VecF::kLanes;

// B^T applied to 4 values (one column or row of a patch).
inline void wino23_bt(const VecF d[4], VecF t[4]) {
  t[0] = d[0] - d[2];
  t[1] = d[1] + d[2];
  t[2] = d[2] - d[1];
  t[3] = d[1] - d[3];
}

// A^T applied to 4 values.
inline void wino23_at(const VecF m[4], VecF o[2]) {
  o[0] = m[0] + m[1] + m[2];
  o[1] = m[1] - m[2] - m[3];
}

// Across kL23 tiles at once: each patch point of kL23 tiles is one gather
// (the patches overlap and sit at a stride), padding lanes zeroed by
// select, not by multiplying, so a NaN or Inf elsewhere in the plane cannot
// leak into them; then all arithmetic is vector.
void wino23_input(const int32_t* idx, const float* keep, int64_t ld, const float* x, int64_t plane, int64_t c0,
                  int64_t c1, float* v, int64_t xi_stride) {
  const VecF half = VecF::set1(0.5f), zero = VecF::zero();
  for (int64_t c = c0; c < c1; ++c) {
    const float* src = x + c * plane;
    for (int64_t t0 = 0; t0 < ld; t0 += kL23) {
      const int64_t at = (t0 / 16) * 256 + t0 % 16;
      VecF d[16];
      for (int p = 0; p < kWino23Points; ++p)
        d[p] = select_lt(VecF::load(keep + at + p * 16), half, zero, gather(src, idx + at + p * 16));
      // Columns first: t[k][j] = sum_i BT[k][i] d[i][j].
      VecF cols[4][4];
      for (int j = 0; j < 4; ++j) {
        const VecF dj[4] = {d[j], d[4 + j], d[8 + j], d[12 + j]};
        VecF t[4];
        wino23_bt(dj, t);
        for (int k = 0; k < 4; ++k) cols[k][j] = t[k];
      }
      float* dst = v + c * ld + t0;
      for (int k = 0; k < 4; ++k) {
        VecF r[4];
        wino23_bt(cols[k], r);
        for (int l = 0; l < 4; ++l) r[l].store(dst + (k * 4 + l) * xi_stride);
      }
    }
  }
}

// Lanes over output channels: one tile's 16 values of kL23 channels are
// contiguous vectors of M[xi]^T, so nothing is gathered.
void wino23_output(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* m, int64_t ldm,
                   int64_t xi_stride, int64_t oc0, int64_t oc1, const float* bias, float* yt, int64_t ld_yt) {
  for (int64_t t = 0; t < n; ++t) {
    const WinoTile& tile = tiles[t];
    const int rows_in = static_cast<int>(std::min<int64_t>(2, (g.out_h - tile.oy + g.dil_h - 1) / g.dil_h));
    const int cols_in = static_cast<int>(std::min<int64_t>(2, (g.out_w - tile.ox + g.dil_w - 1) / g.dil_w));
    for (int64_t oc = oc0; oc < oc1; oc += kL23) {
      const int lanes = static_cast<int>(std::min<int64_t>(oc1 - oc, kL23));
      const float* mt = m + t * ldm + oc;
      // Rows first: q[k][s] = sum_l M[k][l] A[l][s].
      VecF rows[4][2];
      for (int k = 0; k < 4; ++k) {
        VecF mk[4];
        for (int l = 0; l < 4; ++l) mk[l] = VecF::load_n(mt + (k * 4 + l) * xi_stride, lanes);
        wino23_at(mk, rows[k]);
      }
      const VecF b = bias != nullptr ? VecF::load_n(bias + oc, lanes) : VecF::zero();
      for (int s = 0; s < cols_in; ++s) {
        VecF col[4], o[2];
        for (int k = 0; k < 4; ++k) col[k] = rows[k][s];
        wino23_at(col, o);
        const int64_t ox = tile.ox + s * g.dil_w;
        for (int r = 0; r < rows_in; ++r) {
          const int64_t oy = tile.oy + r * g.dil_h;
          (o[r] + b).store_n(yt + (oy * g.out_w + ox) * ld_yt + oc, lanes);
        }
      }
    }
  }
}

}  // namespace
}  // namespace synet
