#include "ref/attention_ref.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include "ref/quantize_ref.h"
#include "thread_pool.h"

namespace synet {

size_t attention_ref_scratch_floats(const AttentionParams& p, int threads) {
  if (p.batch * p.s_q <= 0) return 0;  // nothing to compute
  return static_cast<size_t>(std::max(1, threads)) * static_cast<size_t>(std::max<int64_t>(p.s_k, 1));
}

namespace {

// Row i's softmax over its scores s[0, S_k) (overwritten) and the V rows
// (b's first row at v, stride attention_ld) weighted by it.
void softmax_weighted_sum(const AttentionParams& p, float* s, const float* v, float* y) {
  const int64_t ldv = attention_ld(p, p.d_v);
  float mx = -std::numeric_limits<float>::infinity();
  for (int64_t j = 0; j < p.s_k; ++j) mx = std::max(mx, s[j]);
  float sum = 0.f;
  for (int64_t j = 0; j < p.s_k; ++j) {
    s[j] = std::exp(s[j] - mx);
    sum += s[j];
  }
  const float inv = 1.f / sum;
  std::fill(y, y + p.d_v, 0.f);
  for (int64_t j = 0; j < p.s_k; ++j) {
    const float w = s[j] * inv;
    const float* vr = v + j * ldv;
    for (int64_t c = 0; c < p.d_v; ++c) y[c] += w * vr[c];
  }
}

// Element (j, d) of b's K is k[j * k_row(p) + d * k_col(p)] in any layout
// (k at b's first element).
int64_t k_row(const AttentionParams& p) { return p.k_transposed ? 1 : attention_ld(p, p.d); }
int64_t k_col(const AttentionParams& p) { return p.k_transposed ? p.s_k : 1; }

void attention_row(const AttentionParams& p, const float* q, const float* k, const float* v, float* y, float* s) {
  for (int64_t j = 0; j < p.s_k; ++j) {
    float acc = 0.f;
    for (int64_t d = 0; d < p.d; ++d) acc += q[d] * k[j * k_row(p) + d * k_col(p)];
    s[j] = acc * p.scale;
  }
  softmax_weighted_sum(p, s, v, y);
}

// Rows [0, batch·S_q) split over at most `threads` threads; row(t, r) runs
// row r with thread t's scratch.
template <class RowFn>
void for_rows(const AttentionParams& p, int threads, ThreadPool* pool, RowFn&& row) {
  const int64_t rows = p.batch * p.s_q;
  if (rows <= 0) return;
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max<int64_t>(1, std::min<int64_t>({threads, pool_threads, rows}));
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t)
      for (int64_t r = rows * t / t_count; r < rows * (t + 1) / t_count; ++r) row(t, r);
  });
}

// A thread's slot: which batch·head's K it holds quantized (-1: none yet),
// then the score row, the query row and K.
struct Q8Slot {
  size_t s = 0, qrow = 0, k8 = 0, total = 0;  // byte offsets
};

Q8Slot q8_slot(const AttentionParams& p) {
  auto up = [](size_t n) { return (n + 63) / 64 * 64; };
  Q8Slot l;
  l.s = 64;
  l.qrow = l.s + up(static_cast<size_t>(std::max<int64_t>(p.s_k, 1)) * sizeof(float));
  l.k8 = l.qrow + up(static_cast<size_t>(std::max<int64_t>(p.d, 1)) * sizeof(int32_t));
  l.total = l.k8 + up(static_cast<size_t>(std::max<int64_t>(p.s_k * p.d, 1)));
  return l;
}

}  // namespace

void attention_f32_ref(const AttentionParams& p, const float* q, const float* k, const float* v, float* y,
                       float* scratch, int threads, ThreadPool* pool) {
  for_rows(p, threads, pool, [&](int64_t t, int64_t r) {
    const int64_t b = r / p.s_q, i = r % p.s_q;
    attention_row(p, q + attention_base(p, b, p.s_q, p.d) + i * attention_ld(p, p.d),
                  k + attention_base(p, b, p.s_k, p.d), v + attention_base(p, b, p.s_k, p.d_v),
                  y + attention_base(p, b, p.s_q, p.d_v) + i * attention_ld(p, p.d_v),
                  scratch + t * std::max<int64_t>(p.s_k, 1));
  });
}

float attention_q8_score_scale(const AttentionParams& p, const AttentionQ8Quant& qq) {
  return qq.q_scale * qq.k_scale * p.scale;
}

int8_t attention_q8_quantize_k(float x, float k_scale) {
  return static_cast<int8_t>(quantize_level(x, k_scale, 0, -127.f, 127.f));
}

size_t attention_q8_ref_scratch_bytes(const AttentionParams& p, int threads) {
  if (p.batch * p.s_q <= 0) return 0;
  return static_cast<size_t>(std::max(1, threads)) * q8_slot(p).total;
}

void attention_q8_ref(const AttentionParams& p, const AttentionQ8Quant& qq, const float* q, const float* k,
                      const float* v, float* y, void* scratch, int threads, ThreadPool* pool) {
  const Q8Slot lay = q8_slot(p);
  const float score_scale = attention_q8_score_scale(p, qq);
  if (p.batch * p.s_q <= 0) return;
  for (int t = 0; t < std::max(1, threads); ++t)
    *reinterpret_cast<int64_t*>(static_cast<std::byte*>(scratch) + static_cast<size_t>(t) * lay.total) = -1;
  for_rows(p, threads, pool, [&](int64_t t, int64_t r) {
    std::byte* slot = static_cast<std::byte*>(scratch) + static_cast<size_t>(t) * lay.total;
    auto* quantized_b = reinterpret_cast<int64_t*>(slot);
    auto* s = reinterpret_cast<float*>(slot + lay.s);
    auto* qrow = reinterpret_cast<int32_t*>(slot + lay.qrow);
    auto* k8 = reinterpret_cast<int8_t*>(slot + lay.k8);  // [S_k][D]
    const int64_t b = r / p.s_q, i = r % p.s_q;
    if (*quantized_b != b) {
      const float* kb = k + attention_base(p, b, p.s_k, p.d);
      for (int64_t j = 0; j < p.s_k; ++j)
        for (int64_t d = 0; d < p.d; ++d)
          k8[j * p.d + d] = attention_q8_quantize_k(kb[j * k_row(p) + d * k_col(p)], qq.k_scale);
      *quantized_b = b;
    }
    const float* qi = q + attention_base(p, b, p.s_q, p.d) + i * attention_ld(p, p.d);
    for (int64_t d = 0; d < p.d; ++d)
      qrow[d] = static_cast<int32_t>(quantize_level(qi[d], qq.q_scale, qq.q_zero_point, 0.f, 255.f)) - qq.q_zero_point;
    for (int64_t j = 0; j < p.s_k; ++j) {
      int32_t acc = 0;
      for (int64_t d = 0; d < p.d; ++d) acc += qrow[d] * k8[j * p.d + d];
      s[j] = static_cast<float>(acc) * score_scale;
    }
    softmax_weighted_sum(p, s, v + attention_base(p, b, p.s_k, p.d_v),
                         y + attention_base(p, b, p.s_q, p.d_v) + i * attention_ld(p, p.d_v));
  });
}

}  // namespace synet
