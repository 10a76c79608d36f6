// In-register transpose of a kLanes x kLanes block of VecF, the one shuffle
// vec.h lacks; kept beside it (same four variants, same anonymous-namespace
// rule, see vec.h) for kernels that pack a matrix transposed: a scalar
// element-by-element transpose costs ~1.5 cycles per float, this ~0.2.
//   avx512 16x16: unpack ps, unpack pd, then two rounds of 128-bit shuffles
//   avx2    8x8:  unpack ps, shuffle ps, then 128-bit permutes
//   neon    4x4:  trn1/trn2 on 32- then 64-bit elements
//   1-lane: nothing to do
// and store_interleaved4, four vectors written element-interleaved (a 4-way
// zip): Winograd's output transform turns rows of tiles into output rows
// with it.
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

// dst[4 l + s] <- s4[s] lane l, for s < 4 and l < VecF::kLanes: lane l's
// four values become four consecutive floats (4 kLanes floats written).
inline void store_interleaved4(const VecF s4[4], float* dst) {
#if defined(SYNET_VEC_AVX512)
  // Pairs (s0, s1) and (s2, s3) zipped, then the pairs zipped two by two.
  alignas(64) static const int32_t kZip[4][16] = {{0, 16, 1, 17, 2, 18, 3, 19, 4, 20, 5, 21, 6, 22, 7, 23},
                                                  {8, 24, 9, 25, 10, 26, 11, 27, 12, 28, 13, 29, 14, 30, 15, 31},
                                                  {0, 1, 16, 17, 2, 3, 18, 19, 4, 5, 20, 21, 6, 7, 22, 23},
                                                  {8, 9, 24, 25, 10, 11, 26, 27, 12, 13, 28, 29, 14, 15, 30, 31}};
  const __m512i pair_lo = _mm512_load_si512(kZip[0]), pair_hi = _mm512_load_si512(kZip[1]);
  const __m512i quad_lo = _mm512_load_si512(kZip[2]), quad_hi = _mm512_load_si512(kZip[3]);
  const __m512 p01l = _mm512_permutex2var_ps(s4[0].v, pair_lo, s4[1].v);
  const __m512 p01h = _mm512_permutex2var_ps(s4[0].v, pair_hi, s4[1].v);
  const __m512 p23l = _mm512_permutex2var_ps(s4[2].v, pair_lo, s4[3].v);
  const __m512 p23h = _mm512_permutex2var_ps(s4[2].v, pair_hi, s4[3].v);
  _mm512_storeu_ps(dst, _mm512_permutex2var_ps(p01l, quad_lo, p23l));
  _mm512_storeu_ps(dst + 16, _mm512_permutex2var_ps(p01l, quad_hi, p23l));
  _mm512_storeu_ps(dst + 32, _mm512_permutex2var_ps(p01h, quad_lo, p23h));
  _mm512_storeu_ps(dst + 48, _mm512_permutex2var_ps(p01h, quad_hi, p23h));
#elif defined(SYNET_VEC_AVX2)
  // 4x4 transposes inside each 128-bit half, then the halves in order.
  const __m256 t0 = _mm256_unpacklo_ps(s4[0].v, s4[1].v), t1 = _mm256_unpackhi_ps(s4[0].v, s4[1].v);
  const __m256 t2 = _mm256_unpacklo_ps(s4[2].v, s4[3].v), t3 = _mm256_unpackhi_ps(s4[2].v, s4[3].v);
  const __m256 u0 = _mm256_shuffle_ps(t0, t2, 0x44), u1 = _mm256_shuffle_ps(t0, t2, 0xEE);
  const __m256 u2 = _mm256_shuffle_ps(t1, t3, 0x44), u3 = _mm256_shuffle_ps(t1, t3, 0xEE);
  _mm256_storeu_ps(dst, _mm256_permute2f128_ps(u0, u1, 0x20));
  _mm256_storeu_ps(dst + 8, _mm256_permute2f128_ps(u2, u3, 0x20));
  _mm256_storeu_ps(dst + 16, _mm256_permute2f128_ps(u0, u1, 0x31));
  _mm256_storeu_ps(dst + 24, _mm256_permute2f128_ps(u2, u3, 0x31));
#elif defined(SYNET_VEC_NEON)
  vst4q_f32(dst, float32x4x4_t{{s4[0].v, s4[1].v, s4[2].v, s4[3].v}});
#else
  for (int s = 0; s < 4; ++s) dst[s] = s4[s].v;
#endif
}

}  // namespace
}  // namespace synet
