// Winograd F(4x4,3x3) transforms written once over VecF (kernels/common/vec.h)
// and compiled per kernel set; see winograd_f43.h for the data layout. Like
// vec.h this lives in an anonymous namespace: each per-ISA file gets its own
// copy and exports only a WinoTransforms table.
//
// Both transforms run across VecF::kLanes tiles at once.
#pragma once

#include <algorithm>
#include <cstring>

// GCC 12 reports -W(maybe-)uninitialized inside the AVX-512 unpack
// intrinsics of vec_transpose.h (their `__Y = __Y` placeholder sources, which
// the instructions never read); set around immintrin.h's first inclusion, as
// in attention_impl.h.
#pragma GCC diagnostic push
#if !defined(__clang__)  // GCC's warning group; clang has none of that name
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#pragma GCC diagnostic ignored "-Wuninitialized"
#include "common/vec.h"
#pragma GCC diagnostic pop
#include "common/vec_activation.h"
#include "common/vec_transpose.h"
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

// Lanes [lane0, lane1) of a vector of tiles that are neighbours in one row of
// tiles: lane l is the tile at (oy, ox + 4 (l - lane0)), so output row r of
// these tiles is one contiguous run of the output row oy + r * dil_h, and
// row i of their input patches one of input row iy + i * dil_h.
struct TileRun {
  int32_t lane0, lane1, oy, ox;
};
// Runs per vector of tiles that the row-wise store takes: AVX-512's 16 tiles
// over rows of 6 or more tiles (resnet50's 56x56 and 28x28 layers: 14 and 7).
constexpr int kMaxRuns = 4;

// The runs of tiles [0, lanes) (dil_w 1); 0 when they need more than kMaxRuns.
inline int tile_runs(const WinoTile* tiles, int lanes, TileRun* runs) {
  int count = 0;
  for (int l = 0; l < lanes; ++l) {
    const WinoTile& t = tiles[l];
    if (count > 0) {
      TileRun& last = runs[count - 1];
      if (t.oy == last.oy && t.ox == last.ox + 4 * (l - last.lane0)) {
        last.lane1 = l + 1;
        continue;
      }
    }
    if (count == kMaxRuns) return 0;
    runs[count++] = TileRun{l, l + 1, t.oy, t.ox};
  }
  return count;
}

// V of one vector of tiles from its patches d[i][j]: columns first,
// t[k][j] = sum_i BT[k][i] d[i][j], then rows; stored at dst + xi * xi_stride.
inline void transform_patches(const VecF d[6][6], float* dst, int64_t xi_stride) {
  VecF cols[6][6];
  for (int j = 0; j < 6; ++j) {
    VecF dj[6], r[6];
    for (int i = 0; i < 6; ++i) dj[i] = d[i][j];
    wino_bt(dj, r);
    for (int k = 0; k < 6; ++k) cols[k][j] = r[k];
  }
  for (int k = 0; k < 6; ++k) {
    VecF r[6];
    wino_bt(cols[k], r);
    for (int l = 0; l < 6; ++l) r[l].store(dst + (k * 6 + l) * xi_stride);
  }
}

#if defined(SYNET_VEC_AVX512)
// Bits [lo, hi) of a 64-bit mask, the bounds clamped to [0, 64].
inline uint64_t bits_between(int64_t lo, int64_t hi) {
  lo = std::max<int64_t>(lo, 0);
  hi = std::min<int64_t>(hi, 64);
  if (lo >= hi) return 0;
  const uint64_t below_hi = hi == 64 ? ~uint64_t{0} : (uint64_t{1} << hi) - 1;
  return below_hi & ~((uint64_t{1} << lo) - 1);
}

// Row i of the 16 patches of a vector of tiles in runs: d[j] lane l is value
// (i, j) of lane l's patch, 0 where that lies outside the image or l is in
// no run. Per run, the patch row's values j < 4 of all its lanes are one
// stretch of the input row (4 floats a tile), and values 4, 5 the stretch
// 4 floats on: masked loads of both (a lane's values are 4 l + j of the
// stretch), then each split 4 ways with two-source permutes. Addresses are
// formed as integers: a run's stretch may begin before its row (lane0 > 0)
// or the plane; the masks keep every load inside the row's image columns.
inline void load_patch_row(const float* plane_x, const WinoGeometry& g, const TileRun* runs, int run_count, int iy_off,
                           int ix_off, int i, VecF d[6]) {
  __m512 a[4], b[4];
  for (int k = 0; k < 4; ++k) a[k] = b[k] = _mm512_setzero_ps();
  for (int r = 0; r < run_count; ++r) {
    const TileRun& run = runs[r];
    const int64_t y = run.oy + iy_off + i * g.dil_h;
    if (y < 0 || y >= g.in_h) continue;
    const int64_t col0 = run.ox + ix_off - 4 * run.lane0;  // input column of stretch element 0
    const uint64_t lanes = bits_between(4 * run.lane0, 4 * run.lane1);
    const uint64_t ma = lanes & bits_between(-col0, g.in_w - col0);
    const uint64_t mb = lanes & bits_between(-col0 - 4, g.in_w - col0 - 4);
    const uintptr_t row = reinterpret_cast<uintptr_t>(plane_x + y * g.in_w);
    for (int k = 0; k < 4; ++k) {
      const auto mka = static_cast<__mmask16>(ma >> (16 * k)), mkb = static_cast<__mmask16>(mb >> (16 * k));
      const intptr_t at = static_cast<intptr_t>((col0 + 16 * k) * static_cast<int64_t>(sizeof(float)));
      if (mka != 0) a[k] = _mm512_mask_loadu_ps(a[k], mka, reinterpret_cast<const float*>(row + at));
      if (mkb != 0) b[k] = _mm512_mask_loadu_ps(b[k], mkb, reinterpret_cast<const float*>(row + at + 4 * sizeof(float)));
    }
  }
  alignas(64) static const int32_t kSplit[2][16] = {{0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30},
                                                    {1, 3, 5, 7, 9, 11, 13, 15, 17, 19, 21, 23, 25, 27, 29, 31}};
  const __m512i even = _mm512_load_si512(kSplit[0]), odd = _mm512_load_si512(kSplit[1]);
  // Even elements of lanes 0-7 and 8-15 hold values 0 and 2, odd ones 1 and 3.
  const __m512 e01 = _mm512_permutex2var_ps(a[0], even, a[1]), e23 = _mm512_permutex2var_ps(a[2], even, a[3]);
  const __m512 o01 = _mm512_permutex2var_ps(a[0], odd, a[1]), o23 = _mm512_permutex2var_ps(a[2], odd, a[3]);
  d[0].v = _mm512_permutex2var_ps(e01, even, e23);
  d[2].v = _mm512_permutex2var_ps(e01, odd, e23);
  d[1].v = _mm512_permutex2var_ps(o01, even, o23);
  d[3].v = _mm512_permutex2var_ps(o01, odd, o23);
  const __m512 f01 = _mm512_permutex2var_ps(b[0], even, b[1]), f23 = _mm512_permutex2var_ps(b[2], even, b[3]);
  const __m512 p01 = _mm512_permutex2var_ps(b[0], odd, b[1]), p23 = _mm512_permutex2var_ps(b[2], odd, b[3]);
  d[4].v = _mm512_permutex2var_ps(f01, even, f23);
  d[5].v = _mm512_permutex2var_ps(p01, even, p23);
}

#endif

// Vector t (a tile index of the gather table) of patches: each patch point
// of kL tiles is one gather from the table (winograd_gather_table), padding
// lanes zeroed by select, not by multiplying, so a NaN or Inf elsewhere in
// the plane cannot leak into them. Copying the patches value by value into
// a staging array was a third of resnet50's 56x56 Winograd layers.
inline void gather_patches(const int32_t* idx, const float* keep, int64_t t, const float* src, VecF d[6][6]) {
  const VecF half = VecF::set1(0.5f), zero = VecF::zero();
  const int32_t* ti = idx + (t / 16) * (kWinoPoints * 16) + t % 16;
  const float* tk = keep + (t / 16) * (kWinoPoints * 16) + t % 16;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      const int at = (i * 6 + j) * 16;
      d[i][j] = select_lt(VecF::load(tk + at), half, zero, gather(src, ti + at));
    }
}

// Across kL tiles at once, all arithmetic vector. On AVX-512 (dil_w 1) the
// vectors of tiles in runs load their patches by rows (load_patch_row): 6 x
// 8 masked loads and 14 permutes per channel and vector of 16 tiles instead
// of 36 gathers; the others, and every vector on the other sets, gather.
void wino_input(const WinoGeometry& g, const WinoTile* tiles, const int32_t* idx, const float* keep, int64_t t_first,
                int64_t n_live, int64_t n_pad, const float* x, int64_t plane, int64_t c0, int64_t c1, int64_t channels,
                int nr, float* v, int64_t xi_stride) {
  const VecF zero = VecF::zero();
  // The runs of each vector, found once for all channels, in chunks of
  // vectors whose runs fit on the stack; 0 runs: gathered.
  constexpr int64_t kChunkVectors = 64;
#if defined(SYNET_VEC_AVX512)
  TileRun runs[kChunkVectors][kMaxRuns];
  int run_counts[kChunkVectors];
  const int iy_off = n_live > 0 ? tiles[t_first].iy - tiles[t_first].oy : 0;
  const int ix_off = n_live > 0 ? tiles[t_first].ix - tiles[t_first].ox : 0;
#endif
  for (int64_t v0 = 0; v0 < n_pad; v0 += kChunkVectors * kL) {
    const int64_t v1 = std::min(n_pad, v0 + kChunkVectors * kL);
#if defined(SYNET_VEC_AVX512)
    for (int64_t t0 = v0; t0 < v1 && t0 < n_live; t0 += kL) {
      const int lanes = static_cast<int>(std::min<int64_t>(n_live - t0, kL));
      const int64_t vi = (t0 - v0) / kL;
      run_counts[vi] = g.dil_w == 1 ? tile_runs(tiles + t_first + t0, lanes, runs[vi]) : 0;
    }
#else
    (void)g;
    (void)tiles;
#endif
    for (int64_t c = c0; c < c1; ++c) {
      const float* src = x + c * plane;
      for (int64_t t0 = v0; t0 < v1; t0 += kL) {
        float* dst = v + (t0 / nr) * channels * nr + c * nr + t0 % nr;
        if (t0 >= n_live) {
          // No live tile in these lanes: the transform of an all-padding
          // patch is zero, so store that without gathering it.
          for (int f = 0; f < kWinoPoints; ++f) zero.store(dst + f * xi_stride);
          continue;
        }
        VecF d[6][6];
#if defined(SYNET_VEC_AVX512)
        const int64_t vi = (t0 - v0) / kL;
        if (run_counts[vi] > 0) {
          for (int i = 0; i < 6; ++i) load_patch_row(src, g, runs[vi], run_counts[vi], iy_off, ix_off, i, d[i]);
          transform_patches(d, dst, xi_stride);
          continue;
        }
#endif
        gather_patches(idx, keep, t_first + t0, src, d);
        transform_patches(d, dst, xi_stride);
      }
    }
  }
}

// The first `n` (<= 4) outputs of one tile row: ((src + residual), then the
// activation) into dst, as partial vectors (kL may be more or fewer than 4).
inline void finish_row(const float* src, int n, const float* res, float* dst, const WinoEpilogue& ep) {
  for (int s = 0; s < n; s += kL) {
    const int k = std::min(kL, n - s);
    VecF v = VecF::load_n(src + s, k);
    if (res != nullptr) v = v + VecF::load_n(res + s, k);
    conv_activate(v, ep.act, ep.clip_min, ep.clip_max).store_n(dst + s, k);
  }
}

// A^T M A of kL tiles [t0, t0 + lanes) for one output channel, plus the
// bias: out[r * 4 + s] holds output (r, s) of every tile, lanes over tiles.
inline void output_values(const float* mo, int64_t xi_stride, int64_t t0, int lanes, VecF bias, VecF out[16]) {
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
    for (int r = 0; r < 4; ++r) out[r * 4 + s] = o[r] + bias;
  }
}

// Stores out (output_values) tile by tile: lanes over outputs instead, then
// each tile's rows with residual and activation. Any geometry.
inline void store_tiles(const WinoGeometry& g, const WinoTile* tiles, int lanes, VecF out[16], const float* rp,
                        const WinoEpilogue& ep, float* yp) {
  // [tile lane][16 outputs]: each tile's rows contiguous, for row stores.
  alignas(64) float st[16 * kL];
  for (int q0 = 0; q0 < 16; q0 += kL) {  // kL x kL blocks at a time (kL divides 16)
    transpose_lanes(out + q0);
    for (int l = 0; l < kL; ++l) out[q0 + l].store(st + l * 16 + q0);
  }
  for (int l = 0; l < lanes; ++l) {
    const WinoTile& tile = tiles[l];
    const float* o = st + l * 16;
    const int rows_in = static_cast<int>(std::min<int64_t>(4, (g.out_h - tile.oy + g.dil_h - 1) / g.dil_h));
    const int cols_in = static_cast<int>(std::min<int64_t>(4, (g.out_w - tile.ox + g.dil_w - 1) / g.dil_w));
    for (int r = 0; r < rows_in; ++r) {
      const int64_t at = (tile.oy + r * g.dil_h) * g.out_w + tile.ox;
      if (g.dil_w == 1) {
        finish_row(o + r * 4, cols_in, rp != nullptr ? rp + at : nullptr, yp + at, ep);
        continue;
      }
      for (int s = 0; s < cols_in; ++s) {  // dilated: the row's outputs lie dil_w apart
        const int64_t as = at + s * g.dil_w;
        float val = o[r * 4 + s];
        if (rp != nullptr) val += rp[as];
        yp[as] = sgemm_activate(ep.act, ep.clip_min, ep.clip_max, val);
      }
    }
  }
}

// Stores out (output_values) row by row: output row r's four vectors
// interleaved (element 4 l + s is tile lane l's output s) are each run's
// outputs in order, one contiguous stretch of an output row. On AVX-512, 8
// permutes and a few row-long stores per row instead of a 16 x 16 transpose
// and 64 four-float stores (the output transform of resnet50's 56x56 layer
// 2.9x faster in `perf`). Same values, residual and activation, same order.
inline void store_runs(const WinoGeometry& g, const TileRun* runs, int run_count, const VecF out[16], const float* rp,
                       const WinoEpilogue& ep, float* yp) {
  alignas(64) float st[4 * kL];
  for (int r = 0; r < 4; ++r) {
    store_interleaved4(out + r * 4, st);
    for (int i = 0; i < run_count; ++i) {
      const TileRun& run = runs[i];
      const int64_t y = run.oy + r * g.dil_h;
      if (y >= g.out_h) continue;
      const int len = static_cast<int>(std::min<int64_t>(4 * (run.lane1 - run.lane0), g.out_w - run.ox));
      const int64_t at = y * g.out_w + run.ox;
      const float* src = st + 4 * run.lane0;
      for (int j = 0; j < len; j += kL) {
        const int k = std::min(kL, len - j);
        VecF v = VecF::load_n(src + j, k);
        if (rp != nullptr) v = v + VecF::load_n(rp + at + j, k);
        conv_activate(v, ep.act, ep.clip_min, ep.clip_max).store_n(yp + at + j, k);
      }
    }
  }
}

void wino_output(const WinoGeometry& g, const WinoTile* tiles, int64_t n, const float* m, int64_t ldm,
                 int64_t xi_stride, int64_t oc0, int64_t oc1, const WinoEpilogue& ep, float* y) {
  const int64_t plane_size = g.out_h * g.out_w;
  // The runs of each vector of tiles, found once for all output channels, in
  // chunks of tiles whose runs fit on the stack (4 KB); 0 runs: tile by tile.
  constexpr int64_t kChunkVectors = 64;
  TileRun runs[kChunkVectors][kMaxRuns];
  int run_counts[kChunkVectors];
  for (int64_t c0 = 0; c0 < n; c0 += kChunkVectors * kL) {
    const int64_t c1 = std::min(n, c0 + kChunkVectors * kL);
    for (int64_t t0 = c0; t0 < c1; t0 += kL) {
      const int lanes = static_cast<int>(std::min<int64_t>(c1 - t0, kL));
      const int64_t v = (t0 - c0) / kL;
      run_counts[v] = g.dil_w == 1 ? tile_runs(tiles + t0, lanes, runs[v]) : 0;
    }
    for (int64_t oc = oc0; oc < oc1; ++oc) {
      const float* mo = m + oc * ldm;
      const VecF bias = VecF::set1(ep.bias != nullptr ? ep.bias[oc] : 0.f);
      float* yp = y + oc * plane_size;
      const float* rp = ep.residual != nullptr ? ep.residual + oc * plane_size : nullptr;
      for (int64_t t0 = c0; t0 < c1; t0 += kL) {
        const int lanes = static_cast<int>(std::min<int64_t>(c1 - t0, kL));
        VecF out[16];  // out[r * 4 + s], lanes over tiles
        output_values(mo, xi_stride, t0, lanes, bias, out);
        const int64_t v = (t0 - c0) / kL;
        if (run_counts[v] > 0)
          store_runs(g, runs[v], run_counts[v], out, rp, ep, yp);
        else
          store_tiles(g, tiles + t0, lanes, out, rp, ep, yp);
      }
    }
  }
}

}  // namespace
}  // namespace synet
