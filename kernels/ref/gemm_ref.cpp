#include "ref/gemm_ref.h"

#include <algorithm>

#include "thread_pool.h"

namespace synet {

void gemm_f32_ref(const GemmParams& p, const float* a, const float* b, const float* c, float* y, ThreadPool* pool) {
  parallel_for(pool, p.m, [&](int64_t begin, int64_t end) {
    for (int64_t m = begin; m < end; ++m) {
      float* __restrict yr = y + m * p.n;
      if (p.trans_b) {
        // B is N x K: each output is a dot product of two contiguous-or-strided rows.
        for (int64_t n = 0; n < p.n; ++n) {
          const float* br = b + n * p.k;
          float acc = 0.f;
          for (int64_t kk = 0; kk < p.k; ++kk) acc += (p.trans_a ? a[kk * p.m + m] : a[m * p.k + kk]) * br[kk];
          yr[n] = acc;
        }
      } else {
        std::fill(yr, yr + p.n, 0.f);
        for (int64_t kk = 0; kk < p.k; ++kk) {
          const float av = p.trans_a ? a[kk * p.m + m] : a[m * p.k + kk];
          const float* __restrict br = b + kk * p.n;
          for (int64_t n = 0; n < p.n; ++n) yr[n] += av * br[n];
        }
      }
      for (int64_t n = 0; n < p.n; ++n) {
        float v = p.alpha * yr[n];
        if (c != nullptr) v += p.beta * c[m * p.c_stride_m + n * p.c_stride_n];
        yr[n] = v;
      }
    }
  });
}

}  // namespace synet
