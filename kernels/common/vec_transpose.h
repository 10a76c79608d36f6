// In-register transpose of a kLanes x kLanes block of VecF, the one shuffle
// vec.h lacks; kept beside it (same four variants, same anonymous-namespace
// rule, see vec.h) for kernels that pack a matrix transposed: a scalar
// element-by-element transpose costs ~1.5 cycles per float, this ~0.2.
//   avx512 16x16: unpack ps, unpack pd, then two rounds of 128-bit shuffles
//   avx2    8x8:  unpack ps, shuffle ps, then 128-bit permutes
//   neon    4x4:  trn1/trn2 on 32- then 64-bit elements
//   1-lane: nothing to do
#pragma once

#include "common/vec.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

// r[i] lane j <- r[j] lane i, for i, j < VecF::kLanes.
inline void transpose_lanes(VecF* r) {
#if defined(SYNET_VEC_AVX512)
  __m512 t[16], u[16];
  for (int i = 0; i < 16; i += 2) {
    t[i] = _mm512_unpacklo_ps(r[i].v, r[i + 1].v);
    t[i + 1] = _mm512_unpackhi_ps(r[i].v, r[i + 1].v);
  }
  // u[4g + m], 128-bit lane k: column 4k + m of rows 4g .. 4g+3.
  for (int g = 0; g < 16; g += 4) {
    const __m512d a = _mm512_castps_pd(t[g]), b = _mm512_castps_pd(t[g + 1]);
    const __m512d c = _mm512_castps_pd(t[g + 2]), d = _mm512_castps_pd(t[g + 3]);
    u[g] = _mm512_castpd_ps(_mm512_unpacklo_pd(a, c));
    u[g + 1] = _mm512_castpd_ps(_mm512_unpackhi_pd(a, c));
    u[g + 2] = _mm512_castpd_ps(_mm512_unpacklo_pd(b, d));
    u[g + 3] = _mm512_castpd_ps(_mm512_unpackhi_pd(b, d));
  }
  for (int m = 0; m < 4; ++m) {
    const __m512 v1 = _mm512_shuffle_f32x4(u[m], u[4 + m], 0x88), v2 = _mm512_shuffle_f32x4(u[m], u[4 + m], 0xdd);
    const __m512 v3 = _mm512_shuffle_f32x4(u[8 + m], u[12 + m], 0x88);
    const __m512 v4 = _mm512_shuffle_f32x4(u[8 + m], u[12 + m], 0xdd);
    r[m].v = _mm512_shuffle_f32x4(v1, v3, 0x88);
    r[4 + m].v = _mm512_shuffle_f32x4(v2, v4, 0x88);
    r[8 + m].v = _mm512_shuffle_f32x4(v1, v3, 0xdd);
    r[12 + m].v = _mm512_shuffle_f32x4(v2, v4, 0xdd);
  }
#elif defined(SYNET_VEC_AVX2)
  __m256 t[8], u[8];
  for (int i = 0; i < 8; i += 2) {
    t[i] = _mm256_unpacklo_ps(r[i].v, r[i + 1].v);
    t[i + 1] = _mm256_unpackhi_ps(r[i].v, r[i + 1].v);
  }
  for (int g = 0; g < 8; g += 4) {
    u[g] = _mm256_shuffle_ps(t[g], t[g + 2], 0x44);
    u[g + 1] = _mm256_shuffle_ps(t[g], t[g + 2], 0xEE);
    u[g + 2] = _mm256_shuffle_ps(t[g + 1], t[g + 3], 0x44);
    u[g + 3] = _mm256_shuffle_ps(t[g + 1], t[g + 3], 0xEE);
  }
  for (int m = 0; m < 4; ++m) {
    r[m].v = _mm256_permute2f128_ps(u[m], u[4 + m], 0x20);
    r[4 + m].v = _mm256_permute2f128_ps(u[m], u[4 + m], 0x31);
  }
#elif defined(SYNET_VEC_NEON)
  const float32x4_t t0 = vtrn1q_f32(r[0].v, r[1].v), t1 = vtrn2q_f32(r[0].v, r[1].v);
  const float32x4_t t2 = vtrn1q_f32(r[2].v, r[3].v), t3 = vtrn2q_f32(r[2].v, r[3].v);
  r[0].v = vreinterpretq_f32_f64(vtrn1q_f64(vreinterpretq_f64_f32(t0), vreinterpretq_f64_f32(t2)));
  r[1].v = vreinterpretq_f32_f64(vtrn1q_f64(vreinterpretq_f64_f32(t1), vreinterpretq_f64_f32(t3)));
  r[2].v = vreinterpretq_f32_f64(vtrn2q_f64(vreinterpretq_f64_f32(t0), vreinterpretq_f64_f32(t2)));
  r[3].v = vreinterpretq_f32_f64(vtrn2q_f64(vreinterpretq_f64_f32(t1), vreinterpretq_f64_f32(t3)));
#else
  (void)r;
#endif
}

}  // namespace
}  // namespace synet
