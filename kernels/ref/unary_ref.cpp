#include "ref/unary_ref.h"

#include <cmath>
#include <type_traits>

namespace synet::ref {

namespace {

// Blocks keep thread start-up cost small relative to the work per block.
constexpr int64_t kBlock = 16384;

template <class T, class F>
void map(const T* in, T* out, int64_t n, ThreadPool* pool, F f) {
  const int64_t blocks = (n + kBlock - 1) / kBlock;
  parallel_for(n >= 2 * kBlock ? pool : nullptr, blocks, [&](int64_t b, int64_t e) {
    const int64_t end = e * kBlock < n ? e * kBlock : n;
    for (int64_t i = b * kBlock; i < end; ++i) out[i] = f(in[i]);
  });
}

template <class T>
void neg_int(const T* in, T* out, int64_t n, ThreadPool* pool) {
  using U = std::make_unsigned_t<T>;
  map(in, out, n, pool, [](T x) { return static_cast<T>(U{0} - static_cast<U>(x)); });
}

}  // namespace

void unary_f32(UnaryOp op, const UnaryParams& p, const float* in, float* out, int64_t n, ThreadPool* pool) {
  switch (op) {
    case UnaryOp::kRelu: map(in, out, n, pool, [](float x) { return x < 0.f ? 0.f : x; }); return;
    case UnaryOp::kSigmoid: map(in, out, n, pool, [](float x) { return 1.f / (1.f + std::exp(-x)); }); return;
    case UnaryOp::kHardSigmoid: {
      const float a = p.alpha, b = p.beta;
      map(in, out, n, pool, [a, b](float x) {
        const float y = a * x + b;
        return y < 0.f ? 0.f : (y > 1.f ? 1.f : y);
      });
      return;
    }
    case UnaryOp::kHardSwish:
      map(in, out, n, pool, [](float x) {
        const float y = x * (1.f / 6.f) + 0.5f;
        return x * (y < 0.f ? 0.f : (y > 1.f ? 1.f : y));
      });
      return;
    case UnaryOp::kErf: map(in, out, n, pool, [](float x) { return std::erf(x); }); return;
    case UnaryOp::kSqrt: map(in, out, n, pool, [](float x) { return std::sqrt(x); }); return;
    case UnaryOp::kNeg: map(in, out, n, pool, [](float x) { return -x; }); return;
    case UnaryOp::kExp: map(in, out, n, pool, [](float x) { return std::exp(x); }); return;
    case UnaryOp::kTanh: map(in, out, n, pool, [](float x) { return std::tanh(x); }); return;
  }
}

void neg_i64(const int64_t* in, int64_t* out, int64_t n, ThreadPool* pool) { neg_int(in, out, n, pool); }
void neg_i32(const int32_t* in, int32_t* out, int64_t n, ThreadPool* pool) { neg_int(in, out, n, pool); }

void clip_f32(const float* in, float* out, int64_t n, float lo, float hi, ThreadPool* pool) {
  // min(max(x, lo), hi): when lo > hi everything becomes hi, as in ONNX Runtime.
  map(in, out, n, pool, [lo, hi](float x) {
    const float y = x < lo ? lo : x;
    return y > hi ? hi : y;
  });
}

void clip_i64(const int64_t* in, int64_t* out, int64_t n, int64_t lo, int64_t hi, ThreadPool* pool) {
  map(in, out, n, pool, [lo, hi](int64_t x) {
    const int64_t y = x < lo ? lo : x;
    return y > hi ? hi : y;
  });
}

}  // namespace synet::ref
