// Reference Gemm: Y = alpha * op(A) * op(B) + beta * C, op = optional transpose.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct GemmParams {
  int64_t m = 1, n = 1, k = 1;
  bool trans_a = false, trans_b = false;
  float alpha = 1.f, beta = 1.f;
  // C(m, n) = c[m * c_stride_m + n * c_stride_n]; a stride of 0 broadcasts.
  int64_t c_stride_m = 0, c_stride_n = 0;
};

// c may be nullptr (no C term). Parallel over rows of Y.
void gemm_f32_ref(const GemmParams& p, const float* a, const float* b, const float* c, float* y, ThreadPool* pool);

}  // namespace synet
