#include "common/attention_q8.h"

#include <algorithm>

#include "common/qlinear.h"
#include "common/vecops.h"
#include "thread_pool.h"

namespace synet {

namespace {

constexpr float kLog2e = 1.44269504088896341f;
// 48 query rows per block: 8 of the FP32 set's 6-row tiles, whole MR panels
// of every QGEMM kernel, and a ViT head's 197 x 197 scores in 5 blocks of
// 37 KiB each, which stay in L2 between the GEMM and the softmax.
constexpr int64_t kBlockRows = 48;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
size_t up64(size_t n) { return (n + 63) / 64 * 64; }

}  // namespace

int64_t AttentionQ8Plan::items() const { return p.batch * ceil_div(p.s_q, block_rows); }

AttentionQ8Plan attention_q8_plan(IsaLevel isa, const CpuFeatures* cpu, const AttentionParams& p,
                                  const AttentionQ8Quant& quant, int num_threads, bool allow_dot) {
  AttentionQ8Plan plan;
  plan.uk = attention_ukernel(isa);
  plan.vec = vec_ops(isa) != nullptr ? vec_ops(isa) : &vec_ops_portable();
  plan.p = p;
  plan.quant = quant;
  plan.threads = std::max(1, num_threads);
  plan.block_rows = std::max<int64_t>(1, std::min(kBlockRows, p.s_q));
  const int64_t tail = p.s_q % plan.block_rows;
  // One thread per GEMM: the threads split the (b, block) items instead.
  plan.qk = qlinear_plan(isa, cpu, plan.block_rows, p.s_k, p.d, 1, allow_dot);
  plan.qk_tail = qlinear_plan(isa, cpu, tail > 0 ? tail : plan.block_rows, p.s_k, p.d, 1, allow_dot);
  plan.lds = ceil_div(std::max<int64_t>(p.s_k, 1), 16) * 16;
  plan.col_scale.assign(static_cast<size_t>(ceil_div(std::max<int64_t>(p.s_k, 1), plan.qk.uk.nr) * plan.qk.uk.nr),
                        attention_q8_score_scale(p, quant) * kLog2e);
  plan.name = std::string("attn_q8_") + plan.qk.uk.name + "+" + plan.uk.name;
  const int64_t d_v16 = ceil_div(p.d_v, 16) * 16;
  size_t off = 0;
  auto take = [&](size_t bytes) {
    const size_t at = off;
    off += up64(std::max<size_t>(bytes, 1));
    return at;
  };
  plan.k8 = take(static_cast<size_t>(p.s_k * p.d));
  plan.kpack = take(qlinear_packed_bytes(plan.qk));
  plan.q8 = take(static_cast<size_t>(plan.block_rows * p.d));
  plan.s = take(static_cast<size_t>(plan.block_rows * plan.lds) * sizeof(float));
  plan.o = take(static_cast<size_t>(plan.uk.rows * d_v16) * sizeof(float));
  plan.gemm = take(std::max(qlinear_scratch_bytes(plan.qk), qlinear_scratch_bytes(plan.qk_tail)));
  plan.slot = plan.items() > 0 ? off : 0;
  return plan;
}

void attention_q8_run(const AttentionQ8Plan& plan, const float* q, const float* k, const float* v, float* y,
                      void* scratch, ThreadPool* pool) {
  const int64_t n = plan.items();
  if (n <= 0) return;
  const AttentionParams& p = plan.p;
  const AttentionQ8Quant& qq = plan.quant;
  const int64_t blocks = ceil_div(p.s_q, plan.block_rows);
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max<int64_t>(1, std::min<int64_t>({plan.threads, pool_threads, n}));
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      std::byte* slot = static_cast<std::byte*>(scratch) + static_cast<size_t>(t) * plan.slot;
      auto* k8 = reinterpret_cast<int8_t*>(slot + plan.k8);
      auto* q8 = reinterpret_cast<uint8_t*>(slot + plan.q8);
      auto* s = reinterpret_cast<float*>(slot + plan.s);
      auto* o = reinterpret_cast<float*>(slot + plan.o);
      QgemmEpilogue ep;
      ep.out = QOutType::kF32;
      ep.c = s;
      ep.ldc = plan.lds;
      ep.scale = plan.col_scale.data();
      QlinearWeightsView kview;
      int64_t packed = -1;  // the batch·head whose K is in the slot
      for (int64_t it = n * t / t_count; it < n * (t + 1) / t_count; ++it) {
        const int64_t b = it / blocks, i0 = (it % blocks) * plan.block_rows;
        const int64_t rows = std::min(plan.block_rows, p.s_q - i0);
        if (b != packed) {
          // K is quantized in the layout it comes in ([S_k][D], or [D][S_k]),
          // which the packer reads either way; int8 weights stop at -127.
          // Token-major K (heads > 1) is gathered row by row into [S_k][D].
          const int64_t count = p.s_k * p.d;
          const float* kb = k + attention_base(p, b, p.s_k, p.d);
          if (p.heads == 1) {
            plan.vec->quantize_s8(kb, k8, count, qq.k_scale, 0);
          } else {
            for (int64_t j = 0; j < p.s_k; ++j)
              plan.vec->quantize_s8(kb + j * attention_ld(p, p.d), k8 + j * p.d, p.d, qq.k_scale, 0);
          }
          for (int64_t e = 0; e < count; ++e) k8[e] = std::max<int8_t>(k8[e], -127);
          kview = qlinear_pack_weights_into(plan.qk, k8, p.k_transposed ? p.s_k : p.d, qq.q_zero_point, p.k_transposed,
                                            slot + plan.kpack);
          packed = b;
        }
        const float* qb = q + attention_base(p, b, p.s_q, p.d) + i0 * attention_ld(p, p.d);
        if (p.heads == 1) {
          plan.vec->quantize_u8(qb, q8, rows * p.d, qq.q_scale, qq.q_zero_point);
        } else {
          for (int64_t i = 0; i < rows; ++i)
            plan.vec->quantize_u8(qb + i * attention_ld(p, p.d), q8 + i * p.d, p.d, qq.q_scale, qq.q_zero_point);
        }
        qlinear_run(rows == plan.block_rows ? plan.qk : plan.qk_tail, kview, q8, p.d, ep, slot + plan.gemm, nullptr);
        plan.uk.finish_rows(p, s, plan.lds, rows, v + attention_base(p, b, p.s_k, p.d_v),
                            y + attention_base(p, b, p.s_q, p.d_v) + i0 * attention_ld(p, p.d_v), o);
      }
    }
  });
}

}  // namespace synet
