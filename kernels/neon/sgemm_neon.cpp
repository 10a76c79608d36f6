// gemm_f32_8x12__neon: 8 rows x 3 q-register columns = 24 accumulators, 3 for
// the B row, 2 holding the 8 A values of one k (29 of 32 registers). Lane
// FMAs (vfmaq_laneq_f32) take A from registers, so per k there are 5 loads
// for 24 FMAs. Edge tiles go through a stack tile and the scalar store in
// ref/sgemm_ref.cpp. A variant reads A in place at a k stride
// (fn_strided_a: the pixel-major 1x1 convolution's X). Compiled only on
// aarch64, where NEON is baseline.
#include <arm_neon.h>

#include "common/sgemm.h"
#include "common/ukernel_rows.h"

namespace synet {

namespace {

constexpr int kMr = 8;
constexpr int kNr = 12;

inline float32x4_t activate(float32x4_t v, const SgemmTileEpilogue& ep) {
  switch (ep.act) {
    case ConvActivation::kNone: return v;
    case ConvActivation::kRelu: return vmaxq_f32(v, vdupq_n_f32(0.f));
    case ConvActivation::kClip: return vminq_f32(vmaxq_f32(v, vdupq_n_f32(ep.clip_min)), vdupq_n_f32(ep.clip_max));
    case ConvActivation::kHardSwish: {
      const float32x4_t t =
          vminq_f32(vmaxq_f32(vaddq_f32(v, vdupq_n_f32(3.f)), vdupq_n_f32(0.f)), vdupq_n_f32(6.f));
      return vdivq_f32(vmulq_f32(v, t), vdupq_n_f32(6.f));
    }
  }
  return v;
}

// acc[i][j] += a_lo/a_hi lane i * b_j; lanes must be compile-time constants.
#define SYNET_NEON_ROW(i, av, lane)                               \
  acc[i][0] = vfmaq_laneq_f32(acc[i][0], b0, av, lane);           \
  acc[i][1] = vfmaq_laneq_f32(acc[i][1], b1, av, lane);           \
  acc[i][2] = vfmaq_laneq_f32(acc[i][2], b2, av, lane)

// The R live values of one k of an A read in place (SgemmUkernel::fn_strided_a):
// nothing past them is loaded, since past an edge tile's rows the image
// may end. Lanes past R are zero and never used.
template <int R>
inline void load_live_rows(const float* a, float32x4_t& lo, float32x4_t& hi) {
  lo = hi = vdupq_n_f32(0.f);
  if constexpr (R >= 4) {
    lo = vld1q_f32(a);
  } else {
    if constexpr (R > 0) lo = vld1q_lane_f32(a, lo, 0);
    if constexpr (R > 1) lo = vld1q_lane_f32(a + 1, lo, 1);
    if constexpr (R > 2) lo = vld1q_lane_f32(a + 2, lo, 2);
  }
  if constexpr (R >= 8) {
    hi = vld1q_f32(a + 4);
  } else {
    if constexpr (R > 4) hi = vld1q_lane_f32(a + 4, hi, 0);
    if constexpr (R > 5) hi = vld1q_lane_f32(a + 5, hi, 1);
    if constexpr (R > 6) hi = vld1q_lane_f32(a + 6, hi, 2);
  }
}

// The k loop for the first R rows (R = kMr for interior tiles): an edge
// tile of m < kMr rows (resnet50's 7x7 maps are 49 pixels: 6 panels of 8 and
// one of 1) runs only its rows' FMAs. The rows computed see the same FMAs in
// the same order, so results do not change.
// kInPlace: A at a k stride of lda, read with load_live_rows; otherwise a
// packed [k][8] panel (zero past the edge, so both vectors are loaded).
template <int R, bool kInPlace = false>
inline void accumulate_rows(int64_t kc, const float* a, const float* b, float32x4_t (&acc)[kMr][3],
                            const float* a_next, int64_t lda = kMr) {
#pragma GCC unroll 2
  for (int64_t k = 0; k < kc; ++k) {
    const float32x4_t b0 = vld1q_f32(b), b1 = vld1q_f32(b + 4), b2 = vld1q_f32(b + 8);
    float32x4_t a_lo, a_hi;
    if constexpr (kInPlace) {
      load_live_rows<R>(a, a_lo, a_hi);
    } else {
      a_lo = vld1q_f32(a);
      a_hi = vld1q_f32(a + 4);
    }
    SYNET_NEON_ROW(0, a_lo, 0);
    if constexpr (R > 1) { SYNET_NEON_ROW(1, a_lo, 1); }
    if constexpr (R > 2) { SYNET_NEON_ROW(2, a_lo, 2); }
    if constexpr (R > 3) { SYNET_NEON_ROW(3, a_lo, 3); }
    if constexpr (R > 4) { SYNET_NEON_ROW(4, a_hi, 0); }
    if constexpr (R > 5) { SYNET_NEON_ROW(5, a_hi, 1); }
    if constexpr (R > 6) { SYNET_NEON_ROW(6, a_hi, 2); }
    if constexpr (R > 7) { SYNET_NEON_ROW(7, a_hi, 3); }
    (void)a_hi;
    __builtin_prefetch(a_next + k * kMr);
    a += kInPlace ? lda : kMr;
    b += kNr;
  }
}

template <bool kInPlace>
void ukernel_8x12_impl(int64_t kc, const float* a, int64_t lda, const float* b, float* c, int64_t ldc, int m, int n,
                       bool accumulate, const SgemmTileEpilogue* ep, const float* a_next) {
  float32x4_t acc[kMr][3];
  for (int i = 0; i < kMr; ++i) acc[i][0] = acc[i][1] = acc[i][2] = vdupq_n_f32(0.f);
  with_live_rows<kMr>(
      m, [&](auto rows) { accumulate_rows<decltype(rows)::value, kInPlace>(kc, a, b, acc, a_next, lda); });
  if (m == kMr && n == kNr) {
    for (int i = 0; i < kMr; ++i) {
      float* cr = c + i * ldc;
      for (int j = 0; j < 3; ++j) {
        float32x4_t v = acc[i][j];
        if (accumulate) v = vaddq_f32(v, vld1q_f32(cr + 4 * j));
        if (ep != nullptr) {
          if (ep->row_bias != nullptr) v = vaddq_f32(v, vdupq_n_f32(ep->row_bias[i]));
          if (ep->col_bias != nullptr) v = vaddq_f32(v, vld1q_f32(ep->col_bias + 4 * j));
          if (ep->residual != nullptr) v = vaddq_f32(v, vld1q_f32(ep->residual + i * ep->ld_residual + 4 * j));
          v = activate(v, *ep);
        }
        vst1q_f32(cr + 4 * j, v);
      }
    }
    return;
  }
  alignas(16) float tile[kMr * kNr];
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < 3; ++j) vst1q_f32(tile + i * kNr + 4 * j, acc[i][j]);
  sgemm_store_tile(tile, kNr, c, ldc, m, n, accumulate, ep);
}

void ukernel_8x12(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n, bool accumulate,
                  const SgemmTileEpilogue* ep, const float* a_next) {
  ukernel_8x12_impl<false>(kc, a, kMr, b, c, ldc, m, n, accumulate, ep, a_next);
}

void ukernel_8x12_strided_a(int64_t kc, const float* a, int64_t lda, const float* b, float* c, int64_t ldc, int m,
                            int n, bool accumulate, const SgemmTileEpilogue* ep, const float* a_next) {
  ukernel_8x12_impl<true>(kc, a, lda, b, c, ldc, m, n, accumulate, ep, a_next);
}

#undef SYNET_NEON_ROW

}  // namespace

const SgemmUkernel& sgemm_ukernel_neon() {
  static const SgemmUkernel k{ukernel_8x12, kMr, kNr, "gemm_f32_8x12__neon", nullptr, ukernel_8x12_strided_a};
  return k;
}

}  // namespace synet
