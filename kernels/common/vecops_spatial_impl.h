// Pooling and Resize kernels of the VecOps table (vecops.h), NCHW, written
// once over VecF and compiled per kernel set (anonymous namespace: see vec.h).
//
// Pooling vectorises along the output row. Only the interior columns, whose
// every tap lies inside the input row, take the vector path; the few border
// columns (padding) run the reference's scalar loop. A vector loads one tap
// for kLanes consecutive outputs: contiguous for stride 1, load_even for
// stride 2 (the ResNet stem's 3x3 s2 MaxPool), lane by lane otherwise. Taps
// are visited in the reference's order (rows, then columns) and averages
// divide (not multiply by a reciprocal), so results equal the reference's;
// the one exception is the wide-window average below (PSP bins).
//
// Resize works on precomputed int32 column tables (made in create()):
// gathers for the horizontal pass, plain vector lerps for the vertical one,
// with the reference's operations (no FMA) so the output is identical.
#pragma once

#include <cmath>
#include <cstdint>

#include "common/vec.h"
#include "common/vecops.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kSL = VecF::kLanes;

// Taps j in [0, k) with start + j*d in [lo, hi) (as ref/pool_ref.cpp counts them).
inline int64_t pool_taps_in(int64_t start, int64_t k, int64_t d, int64_t lo, int64_t hi) {
  int64_t n = 0;
  for (int64_t j = 0; j < k; ++j) {
    const int64_t pos = start + j * d;
    n += (pos >= lo && pos < hi) ? 1 : 0;
  }
  return n;
}

// One output element exactly as the reference computes it (border columns).
template <bool kMax>
inline float pool_one(const PoolParams& p, const float* xp, int64_t h0, int64_t w0) {
  float acc = kMax ? -INFINITY : 0.f;
  int64_t count = 0;
  for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
    const int64_t ih = h0 + kh * p.dilation_h;
    if (ih < 0 || ih >= p.in_h) continue;
    const float* xr = xp + ih * p.in_w;
    for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
      const int64_t iw = w0 + kw * p.dilation_w;
      if (iw < 0 || iw >= p.in_w) continue;
      const float v = xr[iw];
      if constexpr (kMax) {
        acc = (v > acc || v != v) ? v : acc;
      } else {
        acc += v;
      }
      ++count;
    }
  }
  if constexpr (!kMax) {
    if (p.count_include_pad)
      count = pool_taps_in(h0, p.kernel_h, p.dilation_h, -p.pad_top, p.in_h + p.pad_bottom) *
              pool_taps_in(w0, p.kernel_w, p.dilation_w, -p.pad_left, p.in_w + p.pad_right);
    acc = count > 0 ? acc / static_cast<float>(count) : 0.f;
  }
  return acc;
}

// kStride: 1 and 2 have dedicated loads, 0 means any other stride.
template <int kStride>
inline VecF load_cols(const float* p, int64_t stride) {
  if constexpr (kStride == 1) {
    return VecF::load(p);
  } else if constexpr (kStride == 2) {
    return load_even(p);
  } else {
    float t[kSL];
    for (int i = 0; i < kSL; ++i) t[i] = p[i * stride];
    return VecF::load(t);
  }
}

template <bool kMax, int kStride>
void pool_rows_t(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  const int64_t sw = p.stride_w;
  // Interior columns [lo, hi): ow*sw - pad_left >= 0 and its last tap < in_w.
  const int64_t last_start = p.in_w - 1 - (p.kernel_w - 1) * p.dilation_w + p.pad_left;
  int64_t hi = last_start >= 0 ? last_start / sw + 1 : 0;
  hi = hi < p.out_w ? hi : p.out_w;
  int64_t lo = p.pad_left > 0 ? (p.pad_left + sw - 1) / sw : 0;
  lo = lo < hi ? lo : hi;
  for (int64_t r = r0; r < r1; ++r) {
    const int64_t plane = r / p.out_h, oh = r % p.out_h;
    const float* xp = x + plane * p.in_h * p.in_w;
    float* yr = y + r * p.out_w;
    const int64_t h0 = oh * p.stride_h - p.pad_top;
    // Taps inside the input form one run of kernel rows (positions grow with kh).
    int64_t kh_lo = 0, kh_hi = p.kernel_h;
    while (kh_lo < kh_hi && h0 + kh_lo * p.dilation_h < 0) ++kh_lo;
    while (kh_hi > kh_lo && h0 + (kh_hi - 1) * p.dilation_h >= p.in_h) --kh_hi;
    const int64_t count =
        p.count_include_pad
            ? pool_taps_in(h0, p.kernel_h, p.dilation_h, -p.pad_top, p.in_h + p.pad_bottom) * p.kernel_w
            : (kh_hi - kh_lo) * p.kernel_w;
    const VecF countv = VecF::set1(static_cast<float>(count));
    int64_t ow = 0;
    for (; ow < lo; ++ow) yr[ow] = pool_one<kMax>(p, xp, h0, ow * sw - p.pad_left);
    auto vector_at = [&](int64_t o) {
      VecF acc = kMax ? VecF::set1(-INFINITY) : VecF::zero();
      // Max: each window row reduced on its own, starting from its first
      // tap, then the rows: the rows' steps are independent, so a 3x3
      // window is 2 + 2 dependent compare-and-max steps instead of one
      // chain of 9 (resnet50's MaxPool ran 2.1-2.8x ORT's). Max with NaN
      // propagation gives the same value in any order; an average's sum
      // keeps its order.
      for (int64_t kh = kh_lo; kh < kh_hi; ++kh) {
        const float* row = xp + (h0 + kh * p.dilation_h) * p.in_w + o * sw - p.pad_left;
        if (kMax) {
          VecF row_max = load_cols<kStride>(row, sw);
          for (int64_t kw = 1; kw < p.kernel_w; ++kw)
            row_max = vmax_nan(row_max, load_cols<kStride>(row + kw * p.dilation_w, sw));
          acc = kh == kh_lo ? row_max : vmax_nan(acc, row_max);
          continue;
        }
        for (int64_t kw = 0; kw < p.kernel_w; ++kw) acc = acc + load_cols<kStride>(row + kw * p.dilation_w, sw);
      }
      if (!kMax) acc = count > 0 ? acc / countv : VecF::zero();
      acc.store(yr + o);
    };
    for (; ow + kSL <= hi; ow += kSL) vector_at(ow);
    // Interior tail: one more vector ending at hi, recomputing (to the same
    // values) a few outputs already stored, instead of the scalar loop.
    if (ow < hi && hi - lo >= kSL) {
      vector_at(hi - kSL);
      ow = hi;
    }
    for (; ow < p.out_w; ++ow) yr[ow] = pool_one<kMax>(p, xp, h0, ow * sw - p.pad_left);
  }
}

// Average over windows at least kWideKernel columns wide when a row has
// fewer than kFewOutputs outputs (the PSP head's adaptive bins: 30x40 ->
// 1x1, 2x2, 3x3): there are too few outputs to fill lanes, so the vector runs
// along each window row instead. This reorders the sum (relative error
// ~1e-7); the thresholds are the same for every kernel set so the choice
// does not depend on the lane count.
constexpr int64_t kWideKernel = 8;
constexpr int64_t kFewOutputs = 16;

inline bool wide_avg_window(const PoolParams& p) {
  return p.dilation_w == 1 && p.kernel_w >= kWideKernel && p.out_w < kFewOutputs;
}

// Per output row the window rows are summed once into column sums (full
// vector loads along the input row; one masked tail per row), and each
// window then reduces its span of the column sums. Loading every window row
// with a masked load instead (14 of 16 lanes for lort's 10x14 bins, 2048
// channels) took 3-6x as long on this machine, the masked loads dominating
// the profile. Windows up to one vector wide add in the same order as that
// did; wider ones sum each column first, within the tolerance above.
constexpr int64_t kWideMaxCols = 2048;  // column-sum buffer on the stack

// A window's sum `acc` (its `rows` in-image rows x `cols` in-image columns)
// divided by the reference's count.
inline float wide_window_average(const PoolParams& p, VecF acc, int64_t h0, int64_t w0, int64_t rows, int64_t cols) {
  int64_t count = cols > 0 ? rows * cols : 0;
  if (p.count_include_pad)
    count = pool_taps_in(h0, p.kernel_h, p.dilation_h, -p.pad_top, p.in_h + p.pad_bottom) *
            pool_taps_in(w0, p.kernel_w, 1, -p.pad_left, p.in_w + p.pad_right);
  return count > 0 ? reduce_add(acc) / static_cast<float>(count) : 0.f;
}

void avgpool_wide_rows_direct(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  for (int64_t r = r0; r < r1; ++r) {
    const int64_t plane = r / p.out_h, oh = r % p.out_h;
    const float* xp = x + plane * p.in_h * p.in_w;
    const int64_t h0 = oh * p.stride_h - p.pad_top;
    for (int64_t ow = 0; ow < p.out_w; ++ow) {
      const int64_t w0 = ow * p.stride_w - p.pad_left;
      const int64_t c0 = w0 > 0 ? w0 : 0, c1 = w0 + p.kernel_w < p.in_w ? w0 + p.kernel_w : p.in_w;
      VecF acc = VecF::zero();
      int64_t rows = 0;
      for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
        const int64_t ih = h0 + kh * p.dilation_h;
        if (ih < 0 || ih >= p.in_h || c1 <= c0) continue;
        ++rows;
        const float* xr = xp + ih * p.in_w;
        int64_t c = c0;
        for (; c + kSL <= c1; c += kSL) acc = acc + VecF::load(xr + c);
        if (c < c1) acc = acc + VecF::load_n(xr + c, static_cast<int>(c1 - c));
      }
      y[r * p.out_w + ow] = wide_window_average(p, acc, h0, w0, rows, c1 - c0);
    }
  }
}

void avgpool_wide_rows(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  if (p.in_w > kWideMaxCols) {
    avgpool_wide_rows_direct(p, x, y, r0, r1);
    return;
  }
  float colsum[kWideMaxCols + kSL];
  const int64_t full = p.in_w / kSL * kSL;
  const int tail = static_cast<int>(p.in_w - full);
  for (int64_t r = r0; r < r1; ++r) {
    const int64_t plane = r / p.out_h, oh = r % p.out_h;
    const float* xp = x + plane * p.in_h * p.in_w;
    const int64_t h0 = oh * p.stride_h - p.pad_top;
    for (int64_t c = 0; c < full + (tail > 0 ? kSL : 0); c += kSL) VecF::zero().store(colsum + c);
    int64_t rows = 0;  // window rows inside the input (the same for every window of this output row)
    for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
      const int64_t ih = h0 + kh * p.dilation_h;
      if (ih < 0 || ih >= p.in_h) continue;
      ++rows;
      const float* xr = xp + ih * p.in_w;
      for (int64_t c = 0; c < full; c += kSL) (VecF::load(colsum + c) + VecF::load(xr + c)).store(colsum + c);
      if (tail > 0) (VecF::load(colsum + full) + VecF::load_n(xr + full, tail)).store(colsum + full);
    }
    for (int64_t ow = 0; ow < p.out_w; ++ow) {
      const int64_t w0 = ow * p.stride_w - p.pad_left;
      const int64_t c0 = w0 > 0 ? w0 : 0, c1 = w0 + p.kernel_w < p.in_w ? w0 + p.kernel_w : p.in_w;
      VecF acc = VecF::zero();
      int64_t c = c0;
      for (; c + kSL <= c1; c += kSL) acc = acc + VecF::load(colsum + c);
      if (c < c1) acc = acc + VecF::load_n(colsum + c, static_cast<int>(c1 - c));
      y[r * p.out_w + ow] = wide_window_average(p, acc, h0, w0, rows, c1 - c0);
    }
  }
}

template <bool kMax>
void pool_rows_impl(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  if (!kMax && wide_avg_window(p))
    avgpool_wide_rows(p, x, y, r0, r1);
  else if (p.stride_w == 1)
    pool_rows_t<kMax, 1>(p, x, y, r0, r1);
  else if (p.stride_w == 2)
    pool_rows_t<kMax, 2>(p, x, y, r0, r1);
  else
    pool_rows_t<kMax, 0>(p, x, y, r0, r1);
}

void maxpool_rows_impl(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  pool_rows_impl<true>(p, x, y, r0, r1);
}
void avgpool_rows_impl(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) {
  pool_rows_impl<false>(p, x, y, r0, r1);
}

// Tails: when the row holds at least one vector, the last vector is redone
// ending at n (rewriting a few outputs with the values they already have)
// instead of a scalar loop; shorter rows run the scalar formula.
void resize_hlerp_impl(const float* s, const int32_t* c0, const int32_t* c1, const float* lx, float* dst,
                       int64_t n) {
  auto at = [&](int64_t j) {
    const VecF a = gather(s, c0 + j), b = gather(s, c1 + j);
    (a + (b - a) * VecF::load(lx + j)).store(dst + j);
  };
  int64_t j = 0;
  for (; j + kSL <= n; j += kSL) at(j);
  if (j < n && n >= kSL) {
    at(n - kSL);
    return;
  }
  for (; j < n; ++j) dst[j] = s[c0[j]] + (s[c1[j]] - s[c0[j]]) * lx[j];
}

void resize_vlerp_impl(const float* top, const float* bot, float ly, float* dst, int64_t n) {
  const VecF w = VecF::set1(ly);
  int64_t j = 0;
  for (; j + kSL <= n; j += kSL) {
    const VecF t = VecF::load(top + j);
    (t + (VecF::load(bot + j) - t) * w).store(dst + j);
  }
  if (j < n) {
    const int k = static_cast<int>(n - j);
    const VecF t = VecF::load_n(top + j, k);
    (t + (VecF::load_n(bot + j, k) - t) * w).store_n(dst + j, k);
  }
}

void resize_gather_impl(const float* s, const int32_t* c0, float* dst, int64_t n) {
  int64_t j = 0;
  for (; j + kSL <= n; j += kSL) gather(s, c0 + j).store(dst + j);
  if (j < n && n >= kSL) {
    gather(s, c0 + n - kSL).store(dst + n - kSL);  // overlapping last vector, as above
    return;
  }
  for (; j < n; ++j) dst[j] = s[c0[j]];
}

}  // namespace
}  // namespace synet
