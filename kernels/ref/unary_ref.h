// Unary elementwise kernels over contiguous buffers. `out` may equal `in`.
#pragma once

#include <cstdint>

#include "thread_pool.h"

namespace synet::ref {

enum class UnaryOp : uint8_t { kRelu, kSigmoid, kHardSigmoid, kHardSwish, kErf, kSqrt, kNeg, kExp, kTanh };

struct UnaryParams {
  float alpha = 0.2f;  // HardSigmoid
  float beta = 0.5f;   // HardSigmoid
};

void unary_f32(UnaryOp op, const UnaryParams& p, const float* in, float* out, int64_t n, ThreadPool* pool);
// Two's-complement negation (INT_MIN stays INT_MIN instead of UB).
void neg_i64(const int64_t* in, int64_t* out, int64_t n, ThreadPool* pool);
void neg_i32(const int32_t* in, int32_t* out, int64_t n, ThreadPool* pool);
// NaN passes through, as in ONNX Runtime.
void clip_f32(const float* in, float* out, int64_t n, float lo, float hi, ThreadPool* pool);
void clip_i64(const int64_t* in, int64_t* out, int64_t n, int64_t lo, int64_t hi, ThreadPool* pool);

}  // namespace synet::ref
