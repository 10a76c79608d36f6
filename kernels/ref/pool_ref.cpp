#include "ref/pool_ref.h"

#include <limits>

#include "thread_pool.h"

namespace synet {

namespace {

// Taps j in [0, k) with start + j*d in [lo, hi).
inline int64_t taps_in(int64_t start, int64_t k, int64_t d, int64_t lo, int64_t hi) {
  int64_t n = 0;
  for (int64_t j = 0; j < k; ++j) {
    const int64_t pos = start + j * d;
    n += (pos >= lo && pos < hi) ? 1 : 0;
  }
  return n;
}

template <bool kMax>
void pool_planes(const PoolParams& p, const float* x, float* y, int64_t begin, int64_t end) {
  for (int64_t plane = begin; plane < end; ++plane) {
    const float* xp = x + plane * p.in_h * p.in_w;
    float* yp = y + plane * p.out_h * p.out_w;
    for (int64_t oh = 0; oh < p.out_h; ++oh) {
      const int64_t h0 = oh * p.stride_h - p.pad_top;
      for (int64_t ow = 0; ow < p.out_w; ++ow) {
        const int64_t w0 = ow * p.stride_w - p.pad_left;
        float acc = kMax ? -std::numeric_limits<float>::infinity() : 0.f;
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
              // NaN propagates, as in PyTorch.
              acc = (v > acc || v != v) ? v : acc;
            } else {
              acc += v;
            }
            ++count;
          }
        }
        if constexpr (!kMax) {
          if (p.count_include_pad) {
            count = taps_in(h0, p.kernel_h, p.dilation_h, -p.pad_top, p.in_h + p.pad_bottom) *
                    taps_in(w0, p.kernel_w, p.dilation_w, -p.pad_left, p.in_w + p.pad_right);
          }
          acc = count > 0 ? acc / static_cast<float>(count) : 0.f;
        }
        yp[oh * p.out_w + ow] = acc;
      }
    }
  }
}

}  // namespace

void maxpool2d_f32_ref(const PoolParams& p, const float* x, float* y, ThreadPool* pool) {
  parallel_for(pool, p.planes, [&](int64_t b, int64_t e) { pool_planes<true>(p, x, y, b, e); });
}

void maxpool2d_u8_ref(const PoolParams& p, const uint8_t* x, uint8_t* y, ThreadPool* pool) {
  parallel_for(pool, p.planes, [&](int64_t begin, int64_t end) {
    for (int64_t plane = begin; plane < end; ++plane)
      for (int64_t oh = 0; oh < p.out_h; ++oh)
        for (int64_t ow = 0; ow < p.out_w; ++ow) {
          uint8_t acc = 0;
          for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
            const int64_t ih = oh * p.stride_h - p.pad_top + kh * p.dilation_h;
            if (ih < 0 || ih >= p.in_h) continue;
            for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
              const int64_t iw = ow * p.stride_w - p.pad_left + kw * p.dilation_w;
              if (iw < 0 || iw >= p.in_w) continue;
              const uint8_t v = x[(plane * p.in_h + ih) * p.in_w + iw];
              acc = v > acc ? v : acc;
            }
          }
          y[(plane * p.out_h + oh) * p.out_w + ow] = acc;
        }
  });
}

void avgpool2d_f32_ref(const PoolParams& p, const float* x, float* y, ThreadPool* pool) {
  parallel_for(pool, p.planes, [&](int64_t b, int64_t e) { pool_planes<false>(p, x, y, b, e); });
}

void global_avgpool_f32_ref(const float* x, float* y, int64_t outer, int64_t inner, ThreadPool* pool) {
  parallel_for(pool, outer, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const float* xi = x + i * inner;
      float acc = 0.f;
      for (int64_t j = 0; j < inner; ++j) acc += xi[j];
      y[i] = inner > 0 ? acc / static_cast<float>(inner) : 0.f;
    }
  });
}

}  // namespace synet
