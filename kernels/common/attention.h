// Fused multi-head attention, flash style (portable driver; the kernel sets
// live in kernels/<isa>/attention_<isa>.cpp, built from attention_impl.h).
//
// Same contract as ref/attention_ref.h. For each (batch·head b, block of
// `rows` query rows) the kernel walks the keys in tiles of `key_tile`:
//   S = scale · Q_blk · K_tileᵀ          (rows x key_tile, per-thread scratch)
//   m' = max(m, rowmax S); P = exp(S - m'); l = l·exp(m - m') + rowsum P
//   O = O·exp(m - m') + P · V_tile       (rows x D_v, per-thread scratch)
// and writes Y = O / l after the last tile, so the S_q x S_k matrix never
// exists; only one tile of it does, per thread.
//
// K is packed once per (thread, b) into `key_chunk`-wide panels of Kᵀ
// ([chunk][D][key_chunk], zero past S_k), so the score micro-kernel loads a
// row of keys as whole vectors and broadcasts one query element. That panel
// (D x S_k rounded up, the size of K itself) is the only per-b scratch.
//
// Work items are (b, query block) pairs in b-major order; thread t of T takes
// items [n·t/T, n·(t+1)/T). Each row is computed the same way whichever thread
// takes it, so results are bit-identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/attention_ref.h"

namespace synet {

class ThreadPool;

// Items [item_begin, item_end) (item = b * query_blocks + block) using one
// thread's scratch slot (slot_floats(p) floats, 64-byte aligned).
using AttentionRangeFn = void (*)(const AttentionParams& p, const float* q, const float* k, const float* v,
                                  float* y, int64_t item_begin, int64_t item_end, float* slot);

// The second half alone, for scores computed elsewhere (common/attention_q8.h):
// rows [0, rows) of s (whole rows of S_k scores already multiplied by scale ·
// log2(e), row stride lds a multiple of 16; lanes [S_k, lds) are overwritten)
// -> softmax -> P·V -> y [rows][D_v]; v is b's first V row and y the first
// output row, rows attention_ld(p, D_v) apart. o: rows x round_up(D_v, 16)
// floats, 64-byte aligned.
using AttentionFinishFn = void (*)(const AttentionParams& p, float* s, int64_t lds, int64_t rows, const float* v,
                                   float* y, float* o);

struct AttentionUkernel {
  AttentionRangeFn run_range = nullptr;
  size_t (*slot_floats)(const AttentionParams& p) = nullptr;
  int rows = 0;       // query rows per block (register tile height)
  int key_chunk = 0;  // keys per Kᵀ panel (register tile width)
  int key_tile = 0;   // keys per online-softmax step (a multiple of key_chunk)
  const char* name = "";  // attn_f32_flash_<rows>x<key_chunk>__<isa>, as in profiles
  AttentionFinishFn finish_rows = nullptr;
};

// The kernel set for `isa`; the portable (1-lane) build when that set is not
// compiled into this binary. The caller has checked that the CPU runs `isa`.
const AttentionUkernel& attention_ukernel(IsaLevel isa);
const AttentionUkernel& attention_ukernel_portable();  // common/attention.cpp
#if defined(SYNET_HAVE_X86_KERNELS)
const AttentionUkernel& attention_ukernel_avx2();    // kernels/avx2/attention_avx2.cpp
const AttentionUkernel& attention_ukernel_avx512();  // kernels/avx512/attention_avx512.cpp
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const AttentionUkernel& attention_ukernel_neon();  // kernels/neon/attention_neon.cpp
#endif

struct AttentionPlan {
  AttentionUkernel uk;
  AttentionParams p;
  int threads = 1;  // scratch slots; run uses at most this many threads
  size_t slot_floats = 0;
  int64_t items() const;  // batch x ceil(s_q / rows)
  size_t scratch_bytes() const { return static_cast<size_t>(threads) * slot_floats * sizeof(float); }
};

AttentionPlan attention_plan(const AttentionUkernel& uk, const AttentionParams& p, int num_threads);

// Never allocates; scratch holds plan.scratch_bytes() (64-byte aligned).
void attention_run(const AttentionPlan& plan, const float* q, const float* k, const float* v, float* y,
                   void* scratch, ThreadPool* pool);

}  // namespace synet
