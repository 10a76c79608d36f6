// Dispatch, plan and threading of the flash-attention kernels, and the
// portable (1-lane) build of attention_impl.h.
#include "common/attention.h"

#include <algorithm>

#include "common/attention_impl.h"
#include "thread_pool.h"

namespace synet {

const AttentionUkernel& attention_ukernel_portable() {
  static const AttentionUkernel k{attention_range, attention_slot_floats, kRows, kKeyChunk, kKeyTile,
                                  "attn_f32_flash__portable", attention_finish_rows};
  return k;
}

const AttentionUkernel& attention_ukernel(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return attention_ukernel_avx512();
    case IsaLevel::kAvx2: return attention_ukernel_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return attention_ukernel_neon();
#endif
    default: return attention_ukernel_portable();
  }
}

int64_t AttentionPlan::items() const {
  return p.batch * ((p.s_q + uk.rows - 1) / uk.rows);
}

AttentionPlan attention_plan(const AttentionUkernel& uk, const AttentionParams& p, int num_threads) {
  AttentionPlan plan;
  plan.uk = uk;
  plan.p = p;
  plan.threads = std::max(1, num_threads);
  // No rows, no scratch: a zero-size batch may still carry large S_k and D.
  plan.slot_floats = plan.items() > 0 ? uk.slot_floats(p) : 0;
  return plan;
}

void attention_run(const AttentionPlan& plan, const float* q, const float* k, const float* v, float* y,
                   void* scratch, ThreadPool* pool) {
  const int64_t n = plan.items();
  if (n <= 0) return;
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max<int64_t>(1, std::min<int64_t>({plan.threads, pool_threads, n}));
  float* base = static_cast<float*>(scratch);
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t)
      plan.uk.run_range(plan.p, q, k, v, y, n * t / t_count, n * (t + 1) / t_count,
                        base + static_cast<size_t>(t) * plan.slot_floats);
  });
}

}  // namespace synet
