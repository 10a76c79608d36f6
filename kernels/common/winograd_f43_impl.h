// Winograd F(4x4,3x3) transforms written once over VecF (kernels/common/vec.h)
// and compiled per kernel set; see winograd_f43.h for the data layout. Like
// vec.h this lives in an anonymous namespace: each per-ISA file gets its own
// copy and exports only a WinoTransforms table.
//
// Both transforms run across VecF::kLanes tiles at once: a tile's 36 inputs
// are gathered into lane t of a staging array (the patches overlap and sit
// at a stride, so this part is scalar), then all arithmetic is vector.
#pragma once

#include <algorithm>
#include <cstring>

#include "common/vec.h"
#include "common/winograd_f43.h"
#include "ref/sgemm_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kL = VecF::kLanes;

// B^T applied to 6 values (one column or row of a patch).
inline void wino_bt(const VecF d[6], VecF t[6]) {
  const VecF four = VecF::set1(4.f), five = VecF::set1(5.f), two = VecF::set1(2.f);
  t[0] = fmadd(four, d[0], d[4]) - five * d[2];
  t[1] = (d[3] + d[4]) - four * (d[1] + d[2]);
  t[2] = fmadd(four, d[1] - d[2], d[4] - d[3]);
  t[3] = fmadd(two, d[3] - d[1], d[4] - d[2]);
  t[4] = fmadd(two, d[1] - d[3], d[4] - d[2]);
  t[5] = fmadd(four, d[1], d[5]) - five * d[3];
}

// A^T applied to 6 values.
inline void wino_at(const VecF m[6], VecF o[4]) {
  const VecF a = m[1] + m[2], b = m[1] - m[2], c = m[3] + m[4], e = m[3] - m[4];
  o[0] = m[0] + a + c;
  o[1] = fmadd(VecF::set1(2.f), e, b);
  o[2] = fmadd(VecF::set1(4.f), c, a);
  o[3] = fmadd(VecF::set1(8.f), e, b) + m[5];
}

// Gathers one tile's 6x6 patch of one channel into lane `lane` of s[36][kL].
inline void gather_patch(const WinoGeometry& g, const WinoTile& tile, const float* plane, float* s, int lane) {
  const bool inside = tile.iy >= 0 && tile.ix >= 0 && tile.iy + 5 * g.dil_h < g.in_h && tile.ix + 5 * g.dil_w < g.in_w;
  if (inside) {
    const float* base = plane + tile.iy * g.in_w + tile.ix;
    for (int i = 0; i < 6; ++i) {
      const float* row = base + i * g.dil_h * g.in_w;
      for (int j = 0; j < 6; ++j) s[(i * 6 + j) * kL + lane] = row[j * g.dil_w];
    }
    return;
  }
  for (int i = 0; i < 6; ++i) {
    const int64_t y = tile.iy + i * g.dil_h;
    const bool row_ok = y >= 0 && y < g.in_h;
    for (int j = 0; j < 6; ++j) {
      const int64_t x = tile.ix + j * g.dil_w;
      s[(i * 6 + j) * kL + lane] = row_ok && x >= 0 && x < g.in_w ? plane[y * g.in_w + x] : 0.f;
    }
  }
}

void wino_input(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* x, int64_t c0, int64_t c1,
                int64_t channels, int nr, float* v, int64_t xi_stride) {
  alignas(64) float s[kWinoPoints * kL];
  const int64_t n_pad = (n + nr - 1) / nr * nr;
  const int64_t plane_size = g.in_h * g.in_w;
  for (int64_t c = c0; c < c1; ++c) {
    const float* plane = x + c * plane_size;
    for (int64_t t0 = 0; t0 < n_pad; t0 += kL) {
      const int lanes = static_cast<int>(std::clamp<int64_t>(n - t0, 0, kL));
      for (int l = 0; l < lanes; ++l) gather_patch(g, tiles[t0 + l], plane, s, l);
      if (lanes < kL)
        for (int p = 0; p < kWinoPoints; ++p)
          for (int l = lanes; l < kL; ++l) s[p * kL + l] = 0.f;
      // Columns first: t[k][j] = sum_i BT[k][i] d[i][j].
      VecF cols[6][6];
      for (int j = 0; j < 6; ++j) {
        VecF d[6], t[6];
        for (int i = 0; i < 6; ++i) d[i] = VecF::load(s + (i * 6 + j) * kL);
        wino_bt(d, t);
        for (int k = 0; k < 6; ++k) cols[k][j] = t[k];
      }
      float* dst = v + (t0 / nr) * channels * nr + c * nr + t0 % nr;
      for (int k = 0; k < 6; ++k) {
        VecF r[6];
        wino_bt(cols[k], r);
        for (int l = 0; l < 6; ++l) r[l].store(dst + (k * 6 + l) * xi_stride);
      }
    }
  }
}

void wino_output(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* m, int64_t ldm,
                 int64_t xi_stride, int64_t oc0, int64_t oc1, const WinoEpilogue& ep, float* y) {
  alignas(64) float st[16 * kL];
  const int64_t plane_size = g.out_h * g.out_w;
  for (int64_t oc = oc0; oc < oc1; ++oc) {
    const float* mo = m + oc * ldm;
    const VecF bias = VecF::set1(ep.bias != nullptr ? ep.bias[oc] : 0.f);
    float* yp = y + oc * plane_size;
    const float* rp = ep.residual != nullptr ? ep.residual + oc * plane_size : nullptr;
    for (int64_t t0 = 0; t0 < n; t0 += kL) {
      const int lanes = static_cast<int>(std::min<int64_t>(n - t0, kL));
      // Rows first: q[k][s] = sum_l M[k][l] A[l][s].
      VecF rows[6][4];
      for (int k = 0; k < 6; ++k) {
        VecF mk[6];
        for (int l = 0; l < 6; ++l) mk[l] = VecF::load_n(mo + (k * 6 + l) * xi_stride + t0, lanes);
        wino_at(mk, rows[k]);
      }
      for (int s = 0; s < 4; ++s) {
        VecF col[6], o[4];
        for (int k = 0; k < 6; ++k) col[k] = rows[k][s];
        wino_at(col, o);
        for (int r = 0; r < 4; ++r) (o[r] + bias).store(st + (r * 4 + s) * kL);
      }
      for (int l = 0; l < lanes; ++l) {
        const WinoTile& tile = tiles[t0 + l];
        for (int r = 0; r < 4; ++r) {
          const int64_t oy = tile.oy + r * g.dil_h;
          if (oy >= g.out_h) break;
          for (int s = 0; s < 4; ++s) {
            const int64_t ox = tile.ox + s * g.dil_w;
            if (ox >= g.out_w) break;
            const int64_t at = oy * g.out_w + ox;
            float val = st[(r * 4 + s) * kL + l];
            if (rp != nullptr) val += rp[at];
            yp[at] = sgemm_activate(ep.act, ep.clip_min, ep.clip_max, val);
          }
        }
      }
    }
  }
}

}  // namespace
}  // namespace synet
