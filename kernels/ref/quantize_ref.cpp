#include "ref/quantize_ref.h"

#include <algorithm>
#include <cmath>

#include "thread_pool.h"

namespace synet {

namespace {

constexpr int64_t kChunk = 1 << 14;

template <class Q>
void quantize(const float* x, Q* q, int64_t n, float scale, int32_t zp, ThreadPool* pool, float lo, float hi) {
  parallel_for(pool, (n + kChunk - 1) / kChunk, [&](int64_t c0, int64_t c1) {
    const int64_t end = std::min(n, c1 * kChunk);
    for (int64_t i = c0 * kChunk; i < end; ++i) q[i] = static_cast<Q>(quantize_level(x[i], scale, zp, lo, hi));
  });
}

template <class Q>
void dequantize(const Q* q, float* x, int64_t n, float scale, int32_t zp, ThreadPool* pool) {
  parallel_for(pool, (n + kChunk - 1) / kChunk, [&](int64_t c0, int64_t c1) {
    const int64_t end = std::min(n, c1 * kChunk);
    for (int64_t i = c0 * kChunk; i < end; ++i) x[i] = static_cast<float>(static_cast<int32_t>(q[i]) - zp) * scale;
  });
}

}  // namespace

void quantize_u8_ref(const float* x, uint8_t* q, int64_t n, float scale, int32_t zero_point, ThreadPool* pool) {
  quantize(x, q, n, scale, zero_point, pool, 0.f, 255.f);
}
void quantize_s8_ref(const float* x, int8_t* q, int64_t n, float scale, int32_t zero_point, ThreadPool* pool) {
  quantize(x, q, n, scale, zero_point, pool, -128.f, 127.f);
}
void dequantize_u8_ref(const uint8_t* q, float* x, int64_t n, float scale, int32_t zero_point, ThreadPool* pool) {
  dequantize(q, x, n, scale, zero_point, pool);
}
void dequantize_s8_ref(const int8_t* q, float* x, int64_t n, float scale, int32_t zero_point, ThreadPool* pool) {
  dequantize(q, x, n, scale, zero_point, pool);
}

}  // namespace synet
