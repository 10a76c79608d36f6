// INT8 GEMM micro-kernel of the neon set without dotprod:
// qgemm_u8s8_4x8__neon. B arrives as int8 B - 128 (b_xor 0x80; the driver
// corrects with the weight row sums). Per row and 4-k group the weights are
// replicated to 16 bytes; smull / smull2 give int16 products of 2 columns x
// 4 k each, and sadalp adds adjacent pairs into int32. One product per int16
// lane: |w * b| <= 128 * 128 fits, where accumulating two products with smlal
// would overflow int16 at (-128) * (-128) * 2. A final addp folds the two
// k pairs of each column. 16 accumulators + 2 B + 1 weight + 2 products.
#include <arm_neon.h>

#include "common/qgemm.h"
#include "common/qgemm_neon_impl.h"

namespace synet {

namespace {

constexpr int kMr = 4;
constexpr int kNr = 8;

void ukernel_4x8(int64_t k4, const void* a_, const uint8_t* b_, int32_t* acc, bool accumulate, const void* a_next) {
  const auto* an = static_cast<const int8_t*>(a_next);
  const auto* a = static_cast<const int8_t*>(a_);
  const auto* b = reinterpret_cast<const int8_t*>(b_);
  int32x4_t c[kMr][4];
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < 4; ++j) c[i][j] = vdupq_n_s32(0);
  for (int64_t g = 0; g < k4; ++g) {
    const int8x16_t b0 = vld1q_s8(b), b1 = vld1q_s8(b + 16);
    const int32x4_t av = vreinterpretq_s32_s8(vld1q_s8(a));
#define SYNET_QROW(I)                                                        \
  {                                                                          \
    const int8x16_t w = vreinterpretq_s8_s32(vdupq_laneq_s32(av, I));        \
    c[I][0] = vpadalq_s16(c[I][0], vmull_s8(vget_low_s8(b0), vget_low_s8(w))); \
    c[I][1] = vpadalq_s16(c[I][1], vmull_high_s8(b0, w));                    \
    c[I][2] = vpadalq_s16(c[I][2], vmull_s8(vget_low_s8(b1), vget_low_s8(w))); \
    c[I][3] = vpadalq_s16(c[I][3], vmull_high_s8(b1, w));                    \
  }
    SYNET_QROW(0)
    SYNET_QROW(1)
    SYNET_QROW(2)
    SYNET_QROW(3)
#undef SYNET_QROW
    __builtin_prefetch(an + g * kMr * 4);
    a += kMr * 4;
    b += kNr * 4;
  }
  // c[i][2h] lanes: (col 4h k01, col 4h k23, col 4h+1 k01, col 4h+1 k23).
  for (int i = 0; i < kMr; ++i)
    for (int h = 0; h < 2; ++h) {
      int32x4_t s = vpaddq_s32(c[i][2 * h], c[i][2 * h + 1]);
      int32_t* p = acc + i * kNr + 4 * h;
      if (accumulate) s = vaddq_s32(s, vld1q_s32(p));
      vst1q_s32(p, s);
    }
}

}  // namespace

const QgemmUkernel& qgemm_ukernel_neon() {
  // Both operands are int8 once the activations are shifted, so the linear
  // form (activations in A) runs the same kernel.
  static const QgemmUkernel uk{ukernel_4x8, tile_epilogue, kMr, kNr, QgemmALayout::kS8x4, 0x80,
                               "qgemm_u8s8_4x8__neon", ukernel_4x8, tile_epilogue_cols};
  return uk;
}

}  // namespace synet
