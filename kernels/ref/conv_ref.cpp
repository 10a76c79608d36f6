#include "ref/conv_ref.h"

#include <algorithm>

#include "thread_pool.h"

namespace synet {

namespace {

// Output columns [lo, hi) whose input column ow*stride + offset lies in [0, in_w).
inline void column_range(int64_t offset, int64_t stride, int64_t in_w, int64_t out_w, int64_t* lo, int64_t* hi) {
  int64_t l = offset >= 0 ? 0 : (-offset + stride - 1) / stride;
  int64_t h = offset > in_w - 1 ? 0 : (in_w - 1 - offset) / stride + 1;
  *lo = std::min(l, out_w);
  *hi = std::min(h, out_w);
}

// Accumulates one input row into NB output rows (NB consecutive output
// channels share the input load, which is what bounds this loop). The
// innermost loop runs over contiguous output columns so the compiler
// vectorizes it; kStride1 makes the input side contiguous too.
template <int NB, bool kStride1>
inline void accumulate_row(float* const* __restrict y, const float* wv, const float* __restrict xrow, int64_t lo,
                           int64_t hi, int64_t stride) {
  if constexpr (NB == 4) {
    float* __restrict y0 = y[0];
    float* __restrict y1 = y[1];
    float* __restrict y2 = y[2];
    float* __restrict y3 = y[3];
    const float w0 = wv[0], w1 = wv[1], w2 = wv[2], w3 = wv[3];
    for (int64_t ow = lo; ow < hi; ++ow) {
      const float xv = kStride1 ? xrow[ow] : xrow[ow * stride];
      y0[ow] += w0 * xv;
      y1[ow] += w1 * xv;
      y2[ow] += w2 * xv;
      y3[ow] += w3 * xv;
    }
  } else {
    float* __restrict y0 = y[0];
    const float w0 = wv[0];
    for (int64_t ow = lo; ow < hi; ++ow) y0[ow] += w0 * (kStride1 ? xrow[ow] : xrow[ow * stride]);
  }
}

// Computes output channels [oc0, oc0 + NB) of batch n; all NB are in one group.
template <int NB, bool kStride1>
void conv_block(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                float* y, int64_t n, int64_t oc0) {
  const int64_t icg = p.in_c / p.group;
  const int64_t ocg = p.out_c / p.group;
  const int64_t g = oc0 / ocg;
  const int64_t plane = p.out_h * p.out_w;
  const int64_t wstride = icg * p.kernel_h * p.kernel_w;  // floats per output channel in w
  float* yc[NB];
  for (int b = 0; b < NB; ++b) yc[b] = y + (n * p.out_c + oc0 + b) * plane;
  const float* xg = x + (n * p.in_c + g * icg) * p.in_h * p.in_w;

  for (int64_t oh = 0; oh < p.out_h; ++oh) {
    float* yr[NB];
    for (int b = 0; b < NB; ++b) {
      yr[b] = yc[b] + oh * p.out_w;
      const float init = bias ? bias[oc0 + b] : 0.f;
      std::fill(yr[b], yr[b] + p.out_w, init);
    }
    for (int64_t ic = 0; ic < icg; ++ic) {
      const float* xc = xg + ic * p.in_h * p.in_w;
      for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
        const int64_t ih = oh * p.stride_h - p.pad_top + kh * p.dilation_h;
        if (ih < 0 || ih >= p.in_h) continue;
        const float* xrow = xc + ih * p.in_w;
        for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
          const int64_t offset = kw * p.dilation_w - p.pad_left;
          int64_t lo, hi;
          column_range(offset, p.stride_w, p.in_w, p.out_w, &lo, &hi);
          if (lo >= hi) continue;
          float wv[NB];
          const int64_t widx = (ic * p.kernel_h + kh) * p.kernel_w + kw;
          for (int b = 0; b < NB; ++b) wv[b] = w[(oc0 + b) * wstride + widx];
          accumulate_row<NB, kStride1>(yr, wv, xrow + offset, lo, hi, p.stride_w);
        }
      }
    }
    for (int b = 0; b < NB; ++b) {
      if (residual) {
        const float* rr = residual + (yr[b] - y);
        for (int64_t ow = 0; ow < p.out_w; ++ow) yr[b][ow] += rr[ow];
      }
      conv_activation_f32(p.activation, p.clip_min, p.clip_max, yr[b], p.out_w);
    }
  }
}

template <bool kStride1>
void conv_range(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                float* y, int64_t begin, int64_t end) {
  const int64_t ocg = p.out_c / p.group;
  int64_t i = begin;
  while (i < end) {
    const int64_t n = i / p.out_c;
    const int64_t oc = i % p.out_c;
    // A block of 4 must stay inside this chunk, this batch item and this group.
    const int64_t group_end = (oc / ocg + 1) * ocg;
    if (i + 4 <= end && oc + 4 <= group_end) {
      conv_block<4, kStride1>(p, x, w, bias, residual, y, n, oc);
      i += 4;
    } else {
      conv_block<1, kStride1>(p, x, w, bias, residual, y, n, oc);
      i += 1;
    }
  }
}

}  // namespace

void conv_activation_f32(ConvActivation act, float clip_min, float clip_max, float* y, int64_t n) {
  switch (act) {
    case ConvActivation::kNone: return;
    case ConvActivation::kRelu:
      for (int64_t i = 0; i < n; ++i) y[i] = y[i] > 0.f ? y[i] : 0.f;
      return;
    case ConvActivation::kClip:
      for (int64_t i = 0; i < n; ++i) y[i] = std::min(std::max(y[i], clip_min), clip_max);
      return;
    case ConvActivation::kHardSwish:
      for (int64_t i = 0; i < n; ++i) y[i] = y[i] * std::min(std::max(y[i] + 3.f, 0.f), 6.f) / 6.f;
      return;
  }
}

void conv2d_f32_ref(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                    float* y, ThreadPool* pool) {
  const bool stride1 = p.stride_w == 1;
  parallel_for(pool, p.batch * p.out_c, [&](int64_t begin, int64_t end) {
    if (stride1)
      conv_range<true>(p, x, w, bias, residual, y, begin, end);
    else
      conv_range<false>(p, x, w, bias, residual, y, begin, end);
  });
}

}  // namespace synet
