#include "ref/batchnorm_ref.h"

#include <cmath>

#include "thread_pool.h"

namespace synet {

void batchnorm_f32_ref(const BatchNormParams& p, const float* x, const float* scale, const float* bias,
                       const float* mean, const float* var, float* y, ThreadPool* pool) {
  parallel_for(pool, p.batch * p.channels, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t c = r % p.channels;
      const float a = scale[c] / std::sqrt(var[c] + p.epsilon);
      const float b = bias[c] - mean[c] * a;
      const float* __restrict xr = x + r * p.spatial;
      float* __restrict yr = y + r * p.spatial;
      for (int64_t i = 0; i < p.spatial; ++i) yr[i] = xr[i] * a + b;
    }
  });
}

}  // namespace synet
