// Reference scaled dot-product attention, the ground truth for the fused
// `Attention` op and its optimized kernels:
//   Y[b] = softmax(scale · Q[b] · K[b]ᵀ, over keys) · V[b]
// for every b of `batch` (the product of the leading dims: batch x heads).
// Q is [S_q, D], K [S_k, D] (or [D, S_k] when k_transposed), V [S_k, D_v],
// Y [S_q, D_v], all row-major and contiguous per b.
#pragma once

#include <cstddef>
#include <cstdint>

namespace synet {

class ThreadPool;

struct AttentionParams {
  int64_t batch = 1;          // batch x heads: independent problems, back to back
  int64_t s_q = 1, s_k = 1;   // query and key counts (s_k >= 1)
  int64_t d = 1, d_v = 1;     // head width of Q/K and of V/Y
  float scale = 1.f;          // applied to Q·Kᵀ before the softmax
  bool k_transposed = false;  // K is stored [D, S_k] (the MatMul operand as exported)
};

// Scratch for attention_f32_ref: one full score row (s_k floats) per thread.
size_t attention_ref_scratch_floats(const AttentionParams& p, int threads);

// Per query row: the whole score row (float dot products in d order), the
// exact softmax with std::exp after subtracting the row maximum, then the
// V rows weighted by it. Rows are split over at most `threads` threads (each
// with its own score row in `scratch`); every row is computed the same way
// whatever the split, so the result does not depend on the thread count.
void attention_f32_ref(const AttentionParams& p, const float* q, const float* k, const float* v, float* y,
                       float* scratch, int threads, ThreadPool* pool);

}  // namespace synet
