#include "ref/attention_ref.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "thread_pool.h"

namespace synet {

size_t attention_ref_scratch_floats(const AttentionParams& p, int threads) {
  if (p.batch * p.s_q <= 0) return 0;  // nothing to compute
  return static_cast<size_t>(std::max(1, threads)) * static_cast<size_t>(std::max<int64_t>(p.s_k, 1));
}

namespace {

void attention_row(const AttentionParams& p, const float* q, const float* k, const float* v, float* y, float* s) {
  // Element (j, d) of K for either layout.
  const int64_t k_row = p.k_transposed ? 1 : p.d, k_col = p.k_transposed ? p.s_k : 1;
  float mx = -std::numeric_limits<float>::infinity();
  for (int64_t j = 0; j < p.s_k; ++j) {
    float acc = 0.f;
    for (int64_t d = 0; d < p.d; ++d) acc += q[d] * k[j * k_row + d * k_col];
    s[j] = acc * p.scale;
    mx = std::max(mx, s[j]);
  }
  float sum = 0.f;
  for (int64_t j = 0; j < p.s_k; ++j) {
    s[j] = std::exp(s[j] - mx);
    sum += s[j];
  }
  const float inv = 1.f / sum;
  std::fill(y, y + p.d_v, 0.f);
  for (int64_t j = 0; j < p.s_k; ++j) {
    const float w = s[j] * inv;
    const float* vr = v + j * p.d_v;
    for (int64_t c = 0; c < p.d_v; ++c) y[c] += w * vr[c];
  }
}

}  // namespace

void attention_f32_ref(const AttentionParams& p, const float* q, const float* k, const float* v, float* y,
                       float* scratch, int threads, ThreadPool* pool) {
  const int64_t rows = p.batch * p.s_q;
  if (rows <= 0) return;
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max<int64_t>(1, std::min<int64_t>({threads, pool_threads, rows}));
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      float* s = scratch + t * std::max<int64_t>(p.s_k, 1);
      for (int64_t r = rows * t / t_count; r < rows * (t + 1) / t_count; ++r) {
        const int64_t b = r / p.s_q, i = r % p.s_q;
        attention_row(p, q + (b * p.s_q + i) * p.d, k + b * p.s_k * p.d, v + b * p.s_k * p.d_v,
                      y + (b * p.s_q + i) * p.d_v, s);
      }
    }
  });
}

}  // namespace synet
