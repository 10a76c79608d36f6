// INT8 GEMM micro-kernel of the neon set on CPUs with dotprod (this folder is
// built with -march=armv8.2-a+dotprod and only called when
// CpuFeatures::has_neon_dotprod): qgemm_u8s8_8x12__neondot. sdot multiplies
// int8 x int8, so B arrives as B - 128 (b_xor 0x80) and the driver adds
// (128 - zb) * sum_k W back; every product and sum stays exact in int32.
// 24 accumulators, 3 B and 2 weight registers (8 rows x 4 k) per 4-k group,
// each weight row picked by lane.
#include <arm_neon.h>

#include "common/qgemm.h"
#include "common/qgemm_neon_impl.h"

namespace synet {

namespace {

constexpr int kMr = 8;
constexpr int kNr = 12;

void ukernel_8x12(int64_t k4, const void* a_, const uint8_t* b_, int32_t* acc, bool accumulate, const void* a_next) {
  const auto* an = static_cast<const int8_t*>(a_next);
  const auto* a = static_cast<const int8_t*>(a_);
  const auto* b = reinterpret_cast<const int8_t*>(b_);
  int32x4_t c[kMr][3];
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < 3; ++j) c[i][j] = vdupq_n_s32(0);
  for (int64_t g = 0; g < k4; ++g) {
    const int8x16_t b0 = vld1q_s8(b), b1 = vld1q_s8(b + 16), b2 = vld1q_s8(b + 32);
    const int8x16_t a0 = vld1q_s8(a), a1 = vld1q_s8(a + 16);
#define SYNET_QDOT(I, A, L)                    \
  c[I][0] = vdotq_laneq_s32(c[I][0], b0, A, L); \
  c[I][1] = vdotq_laneq_s32(c[I][1], b1, A, L); \
  c[I][2] = vdotq_laneq_s32(c[I][2], b2, A, L);
    SYNET_QDOT(0, a0, 0)
    SYNET_QDOT(1, a0, 1)
    SYNET_QDOT(2, a0, 2)
    SYNET_QDOT(3, a0, 3)
    SYNET_QDOT(4, a1, 0)
    SYNET_QDOT(5, a1, 1)
    SYNET_QDOT(6, a1, 2)
    SYNET_QDOT(7, a1, 3)
#undef SYNET_QDOT
    __builtin_prefetch(an + g * kMr * 4);
    a += kMr * 4;
    b += kNr * 4;
  }
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < 3; ++j) {
      int32_t* p = acc + i * kNr + 4 * j;
      vst1q_s32(p, accumulate ? vaddq_s32(c[i][j], vld1q_s32(p)) : c[i][j]);
    }
}

}  // namespace

const QgemmUkernel& qgemm_ukernel_neondot() {
  // sdot is int8 x int8: the linear form (activations in A) runs the same kernel.
  static const QgemmUkernel uk{ukernel_8x12, tile_epilogue, kMr, kNr, QgemmALayout::kS8x4, 0x80,
                               "qgemm_u8s8_8x12__neondot", ukernel_8x12, tile_epilogue_cols};
  return uk;
}

}  // namespace synet
