// The fused attention with INT8 scores (ref: attention_q8_ref, which states
// the arithmetic). Per (batch·head b, block of query rows):
//   1. K of b quantized to int8 and packed as the "weights" of a token-major
//      INT8 GEMM (common/qlinear.h), once per b and thread;
//   2. the block's Q rows quantized to uint8; S = Q8 · K8ᵀ in int32 by the
//      QGEMM micro-kernels, the float epilogue multiplying by the score scale
//      · log2(e) (one per-column scale, the same for every key);
//   3. the FP32 set's softmax and P·V on whole score rows
//      (AttentionUkernel::finish_rows).
// Only one block of scores exists at a time, per thread (block_rows x S_k
// floats), never the S_q x S_k matrix of a head. The int32 sums are exact, so
// S equals the reference's bit for bit; the softmax and P·V are the FP32
// kernel's, within its tolerance of attention_f32_ref's float arithmetic.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "common/attention.h"
#include "common/qgemm.h"
#include "ref/attention_ref.h"

namespace synet {

struct VecOps;
class ThreadPool;

struct AttentionQ8Plan {
  AttentionUkernel uk;          // the FP32 set: finish_rows
  const VecOps* vec = nullptr;  // the quantize loops
  AttentionParams p;
  AttentionQ8Quant quant;
  int64_t block_rows = 0;
  QgemmPlan qk, qk_tail;  // block_rows (tail: S_q % block_rows) tokens x S_k
                          // keys x D; packed K fits both
  int threads = 1;
  int64_t lds = 0;               // score row stride, S_k rounded up to 16
  std::vector<float> col_scale;  // score scale · log2(e), one per key column
  std::string name;              // attn_q8_<qgemm kernel>+<fp32 attention kernel>
  // One thread's slot, byte offsets (each 64-byte aligned).
  size_t k8 = 0, kpack = 0, q8 = 0, s = 0, o = 0, gemm = 0, slot = 0;
  int64_t items() const;  // batch x ceil(S_q / block_rows)
  size_t scratch_bytes() const { return static_cast<size_t>(threads) * slot; }
};

// kScalar gets the portable (1-lane) builds; the runtime's scalar set runs
// attention_q8_ref instead.
AttentionQ8Plan attention_q8_plan(IsaLevel isa, const CpuFeatures* cpu, const AttentionParams& p,
                                  const AttentionQ8Quant& quant, int num_threads, bool allow_dot = true);

// Never allocates; scratch holds plan.scratch_bytes() (64-byte aligned).
// Threads take contiguous item ranges, and every item is computed the same
// way whichever thread takes it: results do not depend on the thread count.
void attention_q8_run(const AttentionQ8Plan& plan, const float* q, const float* k, const float* v, float* y,
                      void* scratch, ThreadPool* pool);

}  // namespace synet
