// Depthwise convolution written once over VecF and compiled per kernel set
// (anonymous namespace: see vec.h). The output row doubles as the
// accumulator: it starts at the bias, each filter tap adds a shifted input
// row over the columns where that tap lands inside the image (so the inner
// loop has no bounds checks), then residual and activation finish it.
#pragma once

#include <algorithm>

#include "common/depthwise_conv.h"
#include "common/vec.h"
#include "common/vec_activation.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

// Output columns [lo, hi) whose input column ox*stride + off lies in [0, w).
inline void tap_range(int64_t out_w, int64_t stride, int64_t off, int64_t w, int64_t* lo, int64_t* hi) {
  *lo = off >= 0 ? 0 : (-off + stride - 1) / stride;
  *hi = off >= w ? 0 : std::min<int64_t>(out_w, (w - 1 - off) / stride + 1);
  if (*hi < *lo) *hi = *lo;
}

inline void axpy_row(float* acc, const float* src, float wv, int64_t n) {
  const VecF wvec = VecF::set1(wv);
  int64_t i = 0;
  for (; i + VecF::kLanes <= n; i += VecF::kLanes)
    fmadd(wvec, VecF::load(src + i), VecF::load(acc + i)).store(acc + i);
  if (i < n) {
    const int r = static_cast<int>(n - i);
    fmadd(wvec, VecF::load_n(src + i, r), VecF::load_n(acc + i, r)).store_n(acc + i, r);
  }
}

// Residual add and activation over n contiguous outputs.
inline void finish(float* acc, const float* res, int64_t n, const ConvParams& p) {
  if (res == nullptr && p.activation == ConvActivation::kNone) return;
  int64_t i = 0;
  for (; i < n; i += VecF::kLanes) {
    const int r = static_cast<int>(std::min<int64_t>(VecF::kLanes, n - i));
    VecF v = VecF::load_n(acc + i, r);
    if (res != nullptr) v = v + VecF::load_n(res + i, r);
    conv_activate(v, p.activation, p.clip_min, p.clip_max).store_n(acc + i, r);
  }
}

// Stride 1 with out_w == in_w (the usual "same" padding): output pixel o of
// the flattened plane reads input o + shift for every tap, so each tap is one
// long vector loop over the plane. Taps that fall off the left or right edge
// of a row are zeroed by a 0/1 column mask per kw (masks[kw * plane + o]).
// The loop range is clipped so that no read leaves the input plane.
void depthwise_flat(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                    float* y, int64_t c0, int64_t c1, const float* masks) {
  const int64_t taps = p.kernel_h * p.kernel_w;
  const int64_t plane = p.out_h * p.out_w, in_plane = p.in_h * p.in_w;
  constexpr int kL = VecF::kLanes;
  for (int64_t c = c0; c < c1; ++c) {
    const float* xc = x + c * in_plane;
    const float* wc = w + c * taps;
    float* acc = y + c * plane;
    const VecF b = VecF::set1(bias != nullptr ? bias[c] : 0.f);
    for (int64_t o = 0; o < plane; o += kL) b.store_n(acc + o, static_cast<int>(std::min<int64_t>(kL, plane - o)));
    for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
      const int64_t dy = kh * p.dilation_h - p.pad_top;
      const int64_t oy0 = std::max<int64_t>(0, -dy), oy1 = std::min<int64_t>(p.out_h, p.in_h - dy);
      if (oy1 <= oy0) continue;
      for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
        const int64_t shift = dy * p.in_w + kw * p.dilation_w - p.pad_left;
        const int64_t lo = std::max(oy0 * p.out_w, -shift), hi = std::min(oy1 * p.out_w, in_plane - shift);
        const float* mk = masks + kw * plane;
        const VecF wv = VecF::set1(wc[kh * p.kernel_w + kw]);
        int64_t o = lo;
        for (; o + kL <= hi; o += kL)
          fmadd(wv * VecF::load(mk + o), VecF::load(xc + o + shift), VecF::load(acc + o)).store(acc + o);
        if (o < hi) {
          const int r = static_cast<int>(hi - o);
          fmadd(wv * VecF::load_n(mk + o, r), VecF::load_n(xc + o + shift, r), VecF::load_n(acc + o, r))
              .store_n(acc + o, r);
        }
      }
    }
    finish(acc, residual != nullptr ? residual + c * plane : nullptr, plane, p);
  }
}

void depthwise_impl(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                    float* y, int64_t c0, int64_t c1) {
  const int64_t taps = p.kernel_h * p.kernel_w;
  const int64_t in_plane = p.in_h * p.in_w, out_plane = p.out_h * p.out_w;
  for (int64_t c = c0; c < c1; ++c) {
    const float* xc = x + c * in_plane;
    const float* wc = w + c * taps;
    float* yc = y + c * out_plane;
    const float b = bias != nullptr ? bias[c] : 0.f;
    for (int64_t oy = 0; oy < p.out_h; ++oy) {
      float* acc = yc + oy * p.out_w;
      for (int64_t ox = 0; ox < p.out_w; ++ox) acc[ox] = b;
      for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
        const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
        if (iy < 0 || iy >= p.in_h) continue;
        const float* row = xc + iy * p.in_w;
        for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
          const int64_t off = kw * p.dilation_w - p.pad_left;
          int64_t lo, hi;
          tap_range(p.out_w, p.stride_w, off, p.in_w, &lo, &hi);
          const float wv = wc[kh * p.kernel_w + kw];
          if (p.stride_w == 1) {
            axpy_row(acc + lo, row + lo + off, wv, hi - lo);
          } else if (p.stride_w == 2) {
            // Vector blocks while the even-lane load (2*kLanes floats)
            // stays inside the row; the rest scalar.
            const VecF wvec = VecF::set1(wv);
            int64_t ox = lo;
            for (; ox + VecF::kLanes <= hi && 2 * (ox + VecF::kLanes) + off <= p.in_w; ox += VecF::kLanes)
              fmadd(wvec, load_even(row + 2 * ox + off), VecF::load(acc + ox)).store(acc + ox);
            for (; ox < hi; ++ox) acc[ox] += wv * row[ox * 2 + off];
          } else {
            for (int64_t ox = lo; ox < hi; ++ox) acc[ox] += wv * row[ox * p.stride_w + off];
          }
        }
      }
      finish(acc, residual != nullptr ? residual + c * out_plane + oy * p.out_w : nullptr, p.out_w, p);
    }
  }
}

}  // namespace
}  // namespace synet
