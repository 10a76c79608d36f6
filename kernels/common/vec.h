// A thin fixed-width float vector for kernels written once and compiled per
// kernel set. A file in kernels/avx512/ (built with -mavx512f ...) that
// includes this header gets 16 lanes of __m512, kernels/avx2/ 8 lanes of
// __m256, kernels/neon/ 4 lanes of float32x4_t, anything else 1 lane of
// plain float (the portable fallback the tests compare against).
//
// Why an anonymous namespace in a header: the same names mean different
// code in each per-ISA translation unit. With external linkage the linker
// would keep one copy of, say, VecF::load for all of them and could run
// AVX-512 code on an AVX2 CPU. Internal linkage keeps every TU's copy its
// own; each per-ISA file exports only a table of plain function pointers.
//
// exp() is a polynomial (Cephes-style range reduction, degree-6 minimax on
// [-ln2/2, ln2/2], about 2 ulp over [-87, 88]) so that Softmax / GELU /
// Sigmoid vectorise; kernels that need libm-exact results keep the scalar
// path in kernels/ref.
//
// NaN rule for vmin/vmax: on x86 they return the second operand when either
// lane is NaN, so kernels that must propagate NaN pass the constant first
// (vmax(zero, x)); vmax_nan propagates from either side.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstring>

#if defined(__AVX512F__)
#include <immintrin.h>
#define SYNET_VEC_AVX512 1
#elif defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define SYNET_VEC_AVX2 1
#elif defined(__ARM_NEON) && defined(__aarch64__)
#include <arm_neon.h>
#define SYNET_VEC_NEON 1
#endif

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see the header comment

#if defined(SYNET_VEC_AVX512)
struct VecF {
  static constexpr int kLanes = 16;
  __m512 v;
  static VecF load(const float* p) { return {_mm512_loadu_ps(p)}; }
  // The first n lanes from p, zero elsewhere; reads nothing past p + n.
  static VecF load_n(const float* p, int n) {
    return {_mm512_maskz_loadu_ps(static_cast<__mmask16>((1u << n) - 1u), p)};
  }
  static VecF set1(float x) { return {_mm512_set1_ps(x)}; }
  static VecF zero() { return {_mm512_setzero_ps()}; }
  void store(float* p) const { _mm512_storeu_ps(p, v); }
  void store_n(float* p, int n) const { _mm512_mask_storeu_ps(p, static_cast<__mmask16>((1u << n) - 1u), v); }
};
inline VecF operator+(VecF a, VecF b) { return {_mm512_add_ps(a.v, b.v)}; }
inline VecF operator-(VecF a, VecF b) { return {_mm512_sub_ps(a.v, b.v)}; }
inline VecF operator*(VecF a, VecF b) { return {_mm512_mul_ps(a.v, b.v)}; }
inline VecF operator/(VecF a, VecF b) { return {_mm512_div_ps(a.v, b.v)}; }
inline VecF fmadd(VecF a, VecF b, VecF c) { return {_mm512_fmadd_ps(a.v, b.v, c.v)}; }  // a*b+c
// GCC 12 warns (-Wmaybe-uninitialized) on the unmasked min/max intrinsics;
// the full-mask zero-masked forms are the same instruction.
inline VecF vmax(VecF a, VecF b) { return {_mm512_maskz_max_ps(static_cast<__mmask16>(0xFFFF), a.v, b.v)}; }
inline VecF vmin(VecF a, VecF b) { return {_mm512_maskz_min_ps(static_cast<__mmask16>(0xFFFF), a.v, b.v)}; }
inline float reduce_add(VecF a) { return _mm512_reduce_add_ps(a.v); }
inline float reduce_max(VecF a) { return _mm512_reduce_max_ps(a.v); }
inline VecF round_nearest(VecF a) { return {_mm512_roundscale_ps(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)}; }
// 2^n for integral-valued n in [-126, 127].
inline VecF pow2i(VecF n) {
  const __m512i e = _mm512_add_epi32(_mm512_cvtps_epi32(n.v), _mm512_set1_epi32(127));
  return {_mm512_castsi512_ps(_mm512_slli_epi32(e, 23))};
}
// Lane-wise a < b ? x : y.
inline VecF select_lt(VecF a, VecF b, VecF x, VecF y) {
  return {_mm512_mask_blend_ps(_mm512_cmp_ps_mask(a.v, b.v, _CMP_LT_OQ), y.v, x.v)};
}
// Lanes base[idx[0]], ..., base[idx[kLanes-1]].
// (The masked form with a zero source: GCC 12 warns that the unmasked one's
// implicit source may be uninitialized.)
inline VecF gather(const float* base, const int32_t* idx) {
  return {_mm512_mask_i32gather_ps(_mm512_setzero_ps(), static_cast<__mmask16>(0xFFFF), _mm512_loadu_si512(idx), base,
                                   4)};
}
// Lanes p[0], p[2], ..., p[2*kLanes-2] (a stride-2 row); reads nothing past the last.
inline VecF load_even(const float* p) {
  const __m512 lo = _mm512_loadu_ps(p);
  const __m512 hi = _mm512_maskz_loadu_ps(static_cast<__mmask16>(0x7FFF), p + 16);
  const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
  return {_mm512_permutex2var_ps(lo, even, hi)};
}
// Lane-wise NaN when a or b is NaN, else max(a, b) (MaxPool's NaN rule).
inline VecF vmax_nan(VecF a, VecF b) {
  const __mmask16 a_ok = _mm512_cmp_ps_mask(a.v, a.v, _CMP_ORD_Q);
  return {_mm512_mask_max_ps(a.v, a_ok, a.v, b.v)};  // maxps returns b when either is NaN
}
// 8-bit levels (QuantizeLinear / DequantizeLinear): store_levels_n writes
// the first n lanes, integral values already clamped to the type's range, as
// bytes; load_levels_n reads n bytes as floats, 0 elsewhere. Neither touches
// memory past n. nan_to_zero: 0 in the lanes where a is NaN.
inline VecF nan_to_zero(VecF a) { return {_mm512_maskz_mov_ps(_mm512_cmp_ps_mask(a.v, a.v, _CMP_ORD_Q), a.v)}; }
inline void store_levels_n(VecF a, uint8_t* p, int n) {
  _mm512_mask_cvtusepi32_storeu_epi8(p, static_cast<__mmask16>((1u << n) - 1u), _mm512_cvtps_epi32(a.v));
}
inline void store_levels_n(VecF a, int8_t* p, int n) {
  _mm512_mask_cvtsepi32_storeu_epi8(p, static_cast<__mmask16>((1u << n) - 1u), _mm512_cvtps_epi32(a.v));
}
inline VecF load_levels_n(const uint8_t* p, int n) {
  const __m128i b = _mm_maskz_loadu_epi8(static_cast<__mmask16>((1u << n) - 1u), p);
  return {_mm512_cvtepi32_ps(_mm512_cvtepu8_epi32(b))};
}
inline VecF load_levels_n(const int8_t* p, int n) {
  const __m128i b = _mm_maskz_loadu_epi8(static_cast<__mmask16>((1u << n) - 1u), p);
  return {_mm512_cvtepi32_ps(_mm512_cvtepi8_epi32(b))};
}

#elif defined(SYNET_VEC_AVX2)
struct VecF {
  static constexpr int kLanes = 8;
  __m256 v;
  static __m256i mask_n(int n) {
    return _mm256_cmpgt_epi32(_mm256_set1_epi32(n), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
  }
  static VecF load(const float* p) { return {_mm256_loadu_ps(p)}; }
  static VecF load_n(const float* p, int n) { return {_mm256_maskload_ps(p, mask_n(n))}; }
  static VecF set1(float x) { return {_mm256_set1_ps(x)}; }
  static VecF zero() { return {_mm256_setzero_ps()}; }
  void store(float* p) const { _mm256_storeu_ps(p, v); }
  void store_n(float* p, int n) const { _mm256_maskstore_ps(p, mask_n(n), v); }
};
inline VecF operator+(VecF a, VecF b) { return {_mm256_add_ps(a.v, b.v)}; }
inline VecF operator-(VecF a, VecF b) { return {_mm256_sub_ps(a.v, b.v)}; }
inline VecF operator*(VecF a, VecF b) { return {_mm256_mul_ps(a.v, b.v)}; }
inline VecF operator/(VecF a, VecF b) { return {_mm256_div_ps(a.v, b.v)}; }
inline VecF fmadd(VecF a, VecF b, VecF c) { return {_mm256_fmadd_ps(a.v, b.v, c.v)}; }
inline VecF vmax(VecF a, VecF b) { return {_mm256_max_ps(a.v, b.v)}; }
inline VecF vmin(VecF a, VecF b) { return {_mm256_min_ps(a.v, b.v)}; }
inline float reduce_add(VecF a) {
  __m128 s = _mm_add_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  s = _mm_add_ps(s, _mm_movehl_ps(s, s));
  s = _mm_add_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}
inline float reduce_max(VecF a) {
  __m128 s = _mm_max_ps(_mm256_castps256_ps128(a.v), _mm256_extractf128_ps(a.v, 1));
  s = _mm_max_ps(s, _mm_movehl_ps(s, s));
  s = _mm_max_ss(s, _mm_movehdup_ps(s));
  return _mm_cvtss_f32(s);
}
inline VecF round_nearest(VecF a) { return {_mm256_round_ps(a.v, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC)}; }
inline VecF pow2i(VecF n) {
  const __m256i e = _mm256_add_epi32(_mm256_cvtps_epi32(n.v), _mm256_set1_epi32(127));
  return {_mm256_castsi256_ps(_mm256_slli_epi32(e, 23))};
}
inline VecF select_lt(VecF a, VecF b, VecF x, VecF y) {
  return {_mm256_blendv_ps(y.v, x.v, _mm256_cmp_ps(a.v, b.v, _CMP_LT_OQ))};
}
inline VecF gather(const float* base, const int32_t* idx) {
  const __m256 all = _mm256_castsi256_ps(_mm256_set1_epi32(-1));
  return {_mm256_mask_i32gather_ps(_mm256_setzero_ps(), base,
                                   _mm256_loadu_si256(reinterpret_cast<const __m256i*>(idx)), all, 4)};
}
inline VecF load_even(const float* p) {
  const __m256 lo = _mm256_loadu_ps(p);
  const __m256 hi = _mm256_maskload_ps(p + 8, VecF::mask_n(7));
  // Per 128-bit half: lo[0], lo[2], hi[0], hi[2]; then put the 64-bit pairs in order.
  const __m256 s = _mm256_shuffle_ps(lo, hi, 0x88);
  return {_mm256_castpd_ps(_mm256_permute4x64_pd(_mm256_castps_pd(s), 0xD8))};
}
inline VecF vmax_nan(VecF a, VecF b) {
  return {_mm256_blendv_ps(_mm256_max_ps(a.v, b.v), a.v, _mm256_cmp_ps(a.v, a.v, _CMP_UNORD_Q))};
}
// 8-bit levels: see the AVX-512 versions. Partial vectors go through a
// stack buffer (AVX2 has no byte-masked load or store).
inline VecF nan_to_zero(VecF a) { return {_mm256_and_ps(a.v, _mm256_cmp_ps(a.v, a.v, _CMP_ORD_Q))}; }
inline __m128i levels_to_i16(VecF a) {  // the 8 lanes as int16, in order
  const __m256i i = _mm256_cvtps_epi32(a.v);
  return _mm_packs_epi32(_mm256_castsi256_si128(i), _mm256_extracti128_si256(i, 1));
}
template <class Q>
inline void store_level_bytes(__m128i b, Q* p, int n) {
  if (n == 8) {
    _mm_storel_epi64(reinterpret_cast<__m128i*>(p), b);
    return;
  }
  alignas(16) Q t[16];
  _mm_store_si128(reinterpret_cast<__m128i*>(t), b);
  std::memcpy(p, t, static_cast<size_t>(n));
}
inline void store_levels_n(VecF a, uint8_t* p, int n) {
  const __m128i w = levels_to_i16(a);
  store_level_bytes(_mm_packus_epi16(w, w), p, n);
}
inline void store_levels_n(VecF a, int8_t* p, int n) {
  const __m128i w = levels_to_i16(a);
  store_level_bytes(_mm_packs_epi16(w, w), p, n);
}
template <class Q>
inline __m128i load_level_bytes(const Q* p, int n) {
  if (n == 8) return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(p));
  alignas(16) Q t[16] = {};
  std::memcpy(t, p, static_cast<size_t>(n));
  return _mm_load_si128(reinterpret_cast<const __m128i*>(t));
}
inline VecF load_levels_n(const uint8_t* p, int n) {
  return {_mm256_cvtepi32_ps(_mm256_cvtepu8_epi32(load_level_bytes(p, n)))};
}
inline VecF load_levels_n(const int8_t* p, int n) {
  return {_mm256_cvtepi32_ps(_mm256_cvtepi8_epi32(load_level_bytes(p, n)))};
}

#elif defined(SYNET_VEC_NEON)
struct VecF {
  static constexpr int kLanes = 4;
  float32x4_t v;
  static VecF load(const float* p) { return {vld1q_f32(p)}; }
  static VecF load_n(const float* p, int n) {
    float t[4] = {0.f, 0.f, 0.f, 0.f};
    std::memcpy(t, p, static_cast<size_t>(n) * sizeof(float));
    return {vld1q_f32(t)};
  }
  static VecF set1(float x) { return {vdupq_n_f32(x)}; }
  static VecF zero() { return {vdupq_n_f32(0.f)}; }
  void store(float* p) const { vst1q_f32(p, v); }
  void store_n(float* p, int n) const {
    float t[4];
    vst1q_f32(t, v);
    std::memcpy(p, t, static_cast<size_t>(n) * sizeof(float));
  }
};
inline VecF operator+(VecF a, VecF b) { return {vaddq_f32(a.v, b.v)}; }
inline VecF operator-(VecF a, VecF b) { return {vsubq_f32(a.v, b.v)}; }
inline VecF operator*(VecF a, VecF b) { return {vmulq_f32(a.v, b.v)}; }
inline VecF operator/(VecF a, VecF b) { return {vdivq_f32(a.v, b.v)}; }
inline VecF fmadd(VecF a, VecF b, VecF c) { return {vfmaq_f32(c.v, a.v, b.v)}; }
inline VecF vmax(VecF a, VecF b) { return {vmaxq_f32(a.v, b.v)}; }
inline VecF vmin(VecF a, VecF b) { return {vminq_f32(a.v, b.v)}; }
inline float reduce_add(VecF a) { return vaddvq_f32(a.v); }
inline float reduce_max(VecF a) { return vmaxvq_f32(a.v); }
inline VecF round_nearest(VecF a) { return {vrndnq_f32(a.v)}; }
inline VecF pow2i(VecF n) {
  const int32x4_t e = vaddq_s32(vcvtq_s32_f32(n.v), vdupq_n_s32(127));
  return {vreinterpretq_f32_s32(vshlq_n_s32(e, 23))};
}
inline VecF select_lt(VecF a, VecF b, VecF x, VecF y) { return {vbslq_f32(vcltq_f32(a.v, b.v), x.v, y.v)}; }
inline VecF gather(const float* base, const int32_t* idx) {
  const float t[4] = {base[idx[0]], base[idx[1]], base[idx[2]], base[idx[3]]};
  return {vld1q_f32(t)};
}
inline VecF load_even(const float* p) {
  const float32x4_t a = vld1q_f32(p), b = vld1q_f32(p + 3);  // p[0..3], p[3..6]
  return {vcombine_f32(vget_low_f32(vuzp1q_f32(a, a)), vget_low_f32(vuzp2q_f32(b, b)))};
}
inline VecF vmax_nan(VecF a, VecF b) { return {vmaxq_f32(a.v, b.v)}; }  // FMAX propagates NaN
// 8-bit levels: see the AVX-512 versions; through a stack buffer.
inline VecF nan_to_zero(VecF a) {
  return {vreinterpretq_f32_u32(vandq_u32(vceqq_f32(a.v, a.v), vreinterpretq_u32_f32(a.v)))};
}
inline int16x8_t levels_to_i16(VecF a) {
  const int16x4_t h = vqmovn_s32(vcvtnq_s32_f32(a.v));
  return vcombine_s16(h, h);
}
inline void store_levels_n(VecF a, uint8_t* p, int n) {
  uint8_t t[8];
  vst1_u8(t, vqmovun_s16(levels_to_i16(a)));
  std::memcpy(p, t, static_cast<size_t>(n));
}
inline void store_levels_n(VecF a, int8_t* p, int n) {
  int8_t t[8];
  vst1_s8(t, vqmovn_s16(levels_to_i16(a)));
  std::memcpy(p, t, static_cast<size_t>(n));
}
inline VecF load_levels_n(const uint8_t* p, int n) {
  uint8_t t[8] = {};
  std::memcpy(t, p, static_cast<size_t>(n));
  return {vcvtq_f32_u32(vmovl_u16(vget_low_u16(vmovl_u8(vld1_u8(t)))))};
}
inline VecF load_levels_n(const int8_t* p, int n) {
  int8_t t[8] = {};
  std::memcpy(t, p, static_cast<size_t>(n));
  return {vcvtq_f32_s32(vmovl_s16(vget_low_s16(vmovl_s8(vld1_s8(t)))))};
}

#else
struct VecF {
  static constexpr int kLanes = 1;
  float v;
  static VecF load(const float* p) { return {*p}; }
  static VecF load_n(const float* p, int n) { return {n > 0 ? *p : 0.f}; }
  static VecF set1(float x) { return {x}; }
  static VecF zero() { return {0.f}; }
  void store(float* p) const { *p = v; }
  void store_n(float* p, int n) const {
    if (n > 0) *p = v;
  }
};
inline VecF operator+(VecF a, VecF b) { return {a.v + b.v}; }
inline VecF operator-(VecF a, VecF b) { return {a.v - b.v}; }
inline VecF operator*(VecF a, VecF b) { return {a.v * b.v}; }
inline VecF operator/(VecF a, VecF b) { return {a.v / b.v}; }
// Not std::fma: without FMA hardware that is a slow library call.
inline VecF fmadd(VecF a, VecF b, VecF c) { return {a.v * b.v + c.v}; }
inline VecF vmax(VecF a, VecF b) { return {a.v > b.v ? a.v : b.v}; }
inline VecF vmin(VecF a, VecF b) { return {a.v < b.v ? a.v : b.v}; }
inline float reduce_add(VecF a) { return a.v; }
inline float reduce_max(VecF a) { return a.v; }
inline VecF round_nearest(VecF a) { return {std::nearbyint(a.v)}; }
inline VecF pow2i(VecF n) {
  if (n.v != n.v) return n;  // NaN (from vexp's NaN input): converting it to int is UB
  const int32_t e = static_cast<int32_t>(n.v) + 127;
  const uint32_t bits = static_cast<uint32_t>(e) << 23;
  float r;
  std::memcpy(&r, &bits, sizeof r);
  return {r};
}
inline VecF select_lt(VecF a, VecF b, VecF x, VecF y) { return {a.v < b.v ? x.v : y.v}; }
inline VecF gather(const float* base, const int32_t* idx) { return {base[idx[0]]}; }
inline VecF load_even(const float* p) { return {p[0]}; }
inline VecF vmax_nan(VecF a, VecF b) { return {a.v != a.v || b.v != b.v ? a.v + b.v : (b.v > a.v ? b.v : a.v)}; }
// 8-bit levels: see the AVX-512 versions.
inline VecF nan_to_zero(VecF a) { return {a.v != a.v ? 0.f : a.v}; }
inline void store_levels_n(VecF a, uint8_t* p, int n) {
  if (n > 0) *p = static_cast<uint8_t>(a.v);
}
inline void store_levels_n(VecF a, int8_t* p, int n) {
  if (n > 0) *p = static_cast<int8_t>(a.v);
}
inline VecF load_levels_n(const uint8_t* p, int n) { return {n > 0 ? static_cast<float>(*p) : 0.f}; }
inline VecF load_levels_n(const int8_t* p, int n) { return {n > 0 ? static_cast<float>(*p) : 0.f}; }
#endif

// e^x, clamped to [-87.3, 88.7] (so the result stays a normal float; below
// the range it returns ~1e-38 rather than 0, which softmax-style sums absorb).
// NaN in gives NaN out: the constant is the first operand of the clamps
// because x86 min/max return their second operand when either is NaN.
inline VecF vexp(VecF x) {
  x = vmin(VecF::set1(88.7f), vmax(VecF::set1(-87.3f), x));
  const VecF n = round_nearest(x * VecF::set1(1.44269504088896341f));
  // r = x - n*ln2 in two steps (Cody-Waite) for accuracy.
  VecF r = fmadd(n, VecF::set1(-0.693359375f), x);
  r = fmadd(n, VecF::set1(2.12194440e-4f), r);
  VecF p = VecF::set1(1.9875691500e-4f);
  p = fmadd(p, r, VecF::set1(1.3981999507e-3f));
  p = fmadd(p, r, VecF::set1(8.3334519073e-3f));
  p = fmadd(p, r, VecF::set1(4.1665795894e-2f));
  p = fmadd(p, r, VecF::set1(1.6666665459e-1f));
  p = fmadd(p, r, VecF::set1(5.0000001201e-1f));
  p = fmadd(p * r, r, r + VecF::set1(1.f));
  return p * pow2i(n);
}

}  // namespace
}  // namespace synet
