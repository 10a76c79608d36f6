#include "ref/matmul_ref.h"

#include <algorithm>

#include "thread_pool.h"

namespace synet {

void matmul_f32_ref(const MatMulParams& p, const float* a, const float* b, float* y, ThreadPool* pool) {
  parallel_for(pool, p.batch * p.m, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t bi = r / p.m, m = r % p.m;
      const float* ab = a + (p.a_offsets ? p.a_offsets[bi] : bi * p.m * p.k) + m * p.k;
      const float* bb = b + (p.b_offsets ? p.b_offsets[bi] : bi * p.k * p.n);
      float* __restrict yr = y + r * p.n;
      std::fill(yr, yr + p.n, 0.f);
      // Row-times-matrix keeps the inner loop contiguous over N for vectorization.
      for (int64_t kk = 0; kk < p.k; ++kk) {
        const float av = ab[kk];
        const float* __restrict br = bb + kk * p.n;
        for (int64_t n = 0; n < p.n; ++n) yr[n] += av * br[n];
      }
    }
  });
}

}  // namespace synet
