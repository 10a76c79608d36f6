#include "ref/layernorm_ref.h"

#include <cmath>

#include "thread_pool.h"

namespace synet {

void layernorm_f32_ref(const LayerNormParams& p, const float* x, const float* scale, const float* bias, float* y,
                       ThreadPool* pool) {
  parallel_for(pool, p.rows, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const float* xr = x + r * p.norm;
      float* yr = y + r * p.norm;
      // Two passes in double: the variance of large, offset rows stays accurate.
      double sum = 0;
      for (int64_t i = 0; i < p.norm; ++i) sum += xr[i];
      const double mean = p.norm > 0 ? sum / static_cast<double>(p.norm) : 0.0;
      double sq = 0;
      for (int64_t i = 0; i < p.norm; ++i) sq += (xr[i] - mean) * (xr[i] - mean);
      const double var = p.norm > 0 ? sq / static_cast<double>(p.norm) : 0.0;
      const auto inv = static_cast<float>(1.0 / std::sqrt(var + static_cast<double>(p.epsilon)));
      const auto meanf = static_cast<float>(mean);
      for (int64_t i = 0; i < p.norm; ++i) {
        const float v = (xr[i] - meanf) * inv * scale[i];
        yr[i] = bias ? v + bias[i] : v;
      }
    }
  });
}

}  // namespace synet
