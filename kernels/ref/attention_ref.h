// Reference scaled dot-product attention, the ground truth for the fused
// `Attention` op and its optimized kernels:
//   Y[b] = softmax(scale · Q[b] · K[b]ᵀ, over keys) · V[b]
// for every b of `batch` (the product of the leading dims: batch x heads).
// Q is [S_q, D], K [S_k, D] (or [D, S_k] when k_transposed), V [S_k, D_v],
// Y [S_q, D_v], all row-major and contiguous per b (heads = 1), or all
// token-major (heads = H > 1): [.., S, H, width], the layout of the Linear
// that made them, so the head split's Transposes need not run. Then b is
// n·H + h, and row i of head h starts at (n·S + i)·H·width + h·width.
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
  bool k_transposed = false;  // K is stored [D, S_k] (the MatMul operand as exported); heads = 1 only
  int64_t heads = 1;          // > 1: operands token-major, heads interleaved (above); divides batch
};

// Row stride, and where b's first row starts, in an operand of `rows` rows
// of `width` floats per batch·head (Q: S_q x D, K: S_k x D, V: S_k x D_v, Y: S_q x D_v).
inline int64_t attention_ld(const AttentionParams& p, int64_t width) { return p.heads * width; }
inline int64_t attention_base(const AttentionParams& p, int64_t b, int64_t rows, int64_t width) {
  return (b / p.heads) * rows * p.heads * width + (b % p.heads) * width;
}

// Scratch for attention_f32_ref: one full score row (s_k floats) per thread.
size_t attention_ref_scratch_floats(const AttentionParams& p, int threads);

// Per query row: the whole score row (float dot products in d order), the
// exact softmax with std::exp after subtracting the row maximum, then the
// V rows weighted by it. Rows are split over at most `threads` threads (each
// with its own score row in `scratch`); every row is computed the same way
// whatever the split, so the result does not depend on the thread count.
void attention_f32_ref(const AttentionParams& p, const float* q, const float* k, const float* v, float* y,
                       float* scratch, int threads, ThreadPool* pool);

// INT8 scores (the `Attention` op with q_scale / q_zero_point / k_scale, which
// `synet calibrate` writes): Q and K are quantized per tensor as ONNX's
// QuantizeLinear does, Q to uint8 with a zero point, K to int8 symmetric
// (zero point 0, saturated to [-127, 127], as int8 weights are), and
//   S[i][j] = float(Σ_d (q8[i][d] - q_zero_point) · k8[j][d]) · score_scale
// with score_scale = q_scale · k_scale · scale (float, in that order), the
// sum exact in int32. The softmax and the product with V stay in float, as in
// attention_f32_ref: with P quantized to uint8 most of a ViT row's 197
// probabilities round to 0 (docs/calibration.md measures what that costs).
struct AttentionQ8Quant {
  float q_scale = 1.f;
  int32_t q_zero_point = 0;  // [0, 255]
  float k_scale = 1.f;
};
float attention_q8_score_scale(const AttentionParams& p, const AttentionQ8Quant& qq);
int8_t attention_q8_quantize_k(float x, float k_scale);  // the K rule above, one value

// Per thread: one score row, one quantized query row and the quantized K of
// one batch·head.
size_t attention_q8_ref_scratch_bytes(const AttentionParams& p, int threads);
void attention_q8_ref(const AttentionParams& p, const AttentionQ8Quant& qq, const float* q, const float* k,
                      const float* v, float* y, void* scratch, int threads, ThreadPool* pool);

}  // namespace synet
