#include "ref/gelu_ref.h"

#include <cmath>

#include "thread_pool.h"

namespace synet {

void gelu_f32_ref(const float* x, float* y, int64_t n, ThreadPool* pool) {
  constexpr float kInvSqrt2 = 0.70710678118654752440f;
  // Chunks of 4096 keep per-task overhead small against erf's cost.
  constexpr int64_t kBlock = 4096;
  parallel_for(pool, (n + kBlock - 1) / kBlock, [&](int64_t begin, int64_t end) {
    const int64_t hi = end * kBlock < n ? end * kBlock : n;
    for (int64_t i = begin * kBlock; i < hi; ++i) y[i] = 0.5f * x[i] * (1.f + std::erf(x[i] * kInvSqrt2));
  });
}

}  // namespace synet
