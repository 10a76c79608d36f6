#include "ref/softmax_ref.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "thread_pool.h"

namespace synet {

void softmax_f32_ref(const SoftmaxParams& p, const float* x, float* y, ThreadPool* pool) {
  parallel_for(pool, p.outer * p.inner, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t o = r / p.inner, i = r % p.inner;
      const float* xr = x + o * p.dim * p.inner + i;
      float* yr = y + o * p.dim * p.inner + i;
      float mx = -std::numeric_limits<float>::infinity();
      for (int64_t d = 0; d < p.dim; ++d) mx = std::max(mx, xr[d * p.inner]);
      float sum = 0.f;
      for (int64_t d = 0; d < p.dim; ++d) {
        const float e = std::exp(xr[d * p.inner] - mx);
        yr[d * p.inner] = e;
        sum += e;
      }
      const float inv = 1.f / sum;
      for (int64_t d = 0; d < p.dim; ++d) yr[d * p.inner] *= inv;
    }
  });
}

}  // namespace synet
