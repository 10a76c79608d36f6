// Reference batched matrix multiply: Y[b] = A[b] (MxK) * B[b] (KxN), all
// row-major. Broadcasting is resolved by the caller into per-batch offsets.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct MatMulParams {
  int64_t batch = 1;
  int64_t m = 1, n = 1, k = 1;
  // Element offsets of batch b's A and B matrices; nullptr means b * m * k (resp. b * k * n).
  const int64_t* a_offsets = nullptr;
  const int64_t* b_offsets = nullptr;
};

// Parallel over batch x rows of Y.
void matmul_f32_ref(const MatMulParams& p, const float* a, const float* b, float* y, ThreadPool* pool);

}  // namespace synet
