// x86 INT8 GEMM micro-kernels and the requantising epilogue, written once
// over a small integer-vector traits struct and compiled per kernel set:
// 512-bit in kernels/avx512 (vpdpbusd when built with VNNI), 256-bit in
// kernels/avx2 (vpdpbusd from AVX-VNNI in qgemm_avx_vnni.cpp). Everything is
// in an anonymous namespace for the reason given in vec.h: each per-ISA
// translation unit must keep its own copy.
//
// Two ways to form the u8 x s8 dot product of a 4-k group exactly:
//   dot:  vpdpbusd sums the four u8*s8 products of each 32-bit lane into it
//         (no intermediate saturation, unlike vpmaddubsw);
//   madd: split the B bytes into the even k (k0, k2) and odd k (k1, k3) as
//         zero-extended int16, and pmaddwd each with the int16 weight pair
//         (w0, w2) / (w1, w3) from the kS16x4 layout. Every product and pair
//         sum fits int32, so this is exact as well.
// The epilogue follows ref/qgemm_ref.h operation for operation; these files
// are built with -ffp-contract=off so the multiply and add stay separate.
#pragma once

#include <immintrin.h>

#include <algorithm>
#include <cstring>

#include "ref/qgemm_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

inline int32_t load_i32(const void* p) {
  int32_t v;
  std::memcpy(&v, p, 4);
  return v;
}

#if defined(__AVX512F__)
struct QVec {
  static constexpr int kLanes = 16;
  using I = __m512i;
  using F = __m512;
  static I zero() { return _mm512_setzero_si512(); }
  static I load(const void* p) { return _mm512_loadu_si512(p); }
  static void store(void* p, I v) { _mm512_storeu_si512(p, v); }
  static I set1(int32_t x) { return _mm512_set1_epi32(x); }
  static I add(I a, I b) { return _mm512_add_epi32(a, b); }
  static I sub(I a, I b) { return _mm512_sub_epi32(a, b); }
  static I madd16(I a, I b) { return _mm512_madd_epi16(a, b); }
  static I low_bytes(I a) { return _mm512_and_si512(a, _mm512_set1_epi16(0x00FF)); }
  static I high_bytes(I a) { return _mm512_srli_epi16(a, 8); }
  static I low_bytes_signed(I a) { return _mm512_srai_epi16(_mm512_slli_epi16(a, 8), 8); }
  static I high_bytes_signed(I a) { return _mm512_srai_epi16(a, 8); }
#if defined(__AVX512VNNI__)
  static I dot(I acc, I u8, I s8) { return _mm512_dpbusd_epi32(acc, u8, s8); }
#endif
  static __mmask16 mask(int n) { return static_cast<__mmask16>((1u << n) - 1u); }
  // Zero-masked forms with a full mask throughout: GCC 12 warns
  // (-Wmaybe-uninitialized) on the unmasked conversions' undefined source.
  static constexpr __mmask16 kAll = 0xFFFF;
  static I load_u8(const uint8_t* p, int n) {
    return _mm512_maskz_cvtepu8_epi32(kAll, _mm_maskz_loadu_epi8(mask(n), p));
  }
  // Narrow in a register, then a plain or byte-masked store: the masked
  // memory form of vpmovdb is microcoded on AMD Zen and was 30 % of the
  // epilogue's time there.
  static void store_u8(uint8_t* p, I v, int n) {
    const __m128i b = _mm512_maskz_cvtepi32_epi8(kAll, v);
    if (n == kLanes) {
      _mm_storeu_si128(reinterpret_cast<__m128i*>(p), b);
    } else {
      _mm_mask_storeu_epi8(p, mask(n), b);
    }
  }
  static F cvt(I a) { return _mm512_maskz_cvtepi32_ps(kAll, a); }
  static I cvt_nearest(F a) { return _mm512_maskz_cvtps_epi32(kAll, a); }  // MXCSR: round to nearest even
  static F set1f(float x) { return _mm512_set1_ps(x); }
  static F mul(F a, F b) { return _mm512_mul_ps(a, b); }
  static F addf(F a, F b) { return _mm512_add_ps(a, b); }
  // a > b ? a : b and a < b ? a : b, as the reference's compares (the
  // zero-masked forms: GCC 12 warns on the unmasked ones).
  static F max(F a, F b) { return _mm512_maskz_max_ps(static_cast<__mmask16>(0xFFFF), a, b); }
  static F min(F a, F b) { return _mm512_maskz_min_ps(static_cast<__mmask16>(0xFFFF), a, b); }
  static void store_f32(float* p, F v, int n) { _mm512_mask_storeu_ps(p, mask(n), v); }
  static F load_f32(const float* p, int n) { return _mm512_maskz_loadu_ps(mask(n), p); }
};
#else
struct QVec {
  static constexpr int kLanes = 8;
  using I = __m256i;
  using F = __m256;
  static I zero() { return _mm256_setzero_si256(); }
  static I load(const void* p) { return _mm256_loadu_si256(static_cast<const __m256i*>(p)); }
  static void store(void* p, I v) { _mm256_storeu_si256(static_cast<__m256i*>(p), v); }
  static I set1(int32_t x) { return _mm256_set1_epi32(x); }
  static I add(I a, I b) { return _mm256_add_epi32(a, b); }
  static I sub(I a, I b) { return _mm256_sub_epi32(a, b); }
  static I madd16(I a, I b) { return _mm256_madd_epi16(a, b); }
  static I low_bytes(I a) { return _mm256_and_si256(a, _mm256_set1_epi16(0x00FF)); }
  static I high_bytes(I a) { return _mm256_srli_epi16(a, 8); }
  static I low_bytes_signed(I a) { return _mm256_srai_epi16(_mm256_slli_epi16(a, 8), 8); }
  static I high_bytes_signed(I a) { return _mm256_srai_epi16(a, 8); }
#if defined(__AVXVNNI__)
  static I dot(I acc, I u8, I s8) { return _mm256_dpbusd_avx_epi32(acc, u8, s8); }
#endif
  static I load_u8(const uint8_t* p, int n) {
    uint8_t buf[8] = {};
    std::memcpy(buf, p, static_cast<size_t>(n));
    return _mm256_cvtepu8_epi32(_mm_loadl_epi64(reinterpret_cast<const __m128i*>(buf)));
  }
  // v holds values in [0, 255] already.
  static void store_u8(uint8_t* p, I v, int n) {
    const __m128i w16 = _mm_packus_epi32(_mm256_castsi256_si128(v), _mm256_extracti128_si256(v, 1));
    const __m128i w8 = _mm_packus_epi16(w16, w16);
    uint8_t buf[16];
    _mm_storeu_si128(reinterpret_cast<__m128i*>(buf), w8);
    std::memcpy(p, buf, static_cast<size_t>(n));
  }
  static F cvt(I a) { return _mm256_cvtepi32_ps(a); }
  static I cvt_nearest(F a) { return _mm256_cvtps_epi32(a); }
  static F set1f(float x) { return _mm256_set1_ps(x); }
  static F mul(F a, F b) { return _mm256_mul_ps(a, b); }
  static F addf(F a, F b) { return _mm256_add_ps(a, b); }
  static F max(F a, F b) { return _mm256_max_ps(a, b); }
  static F min(F a, F b) { return _mm256_min_ps(a, b); }
  static void store_f32(float* p, F v, int n) {
    if (n == kLanes) {
      _mm256_storeu_ps(p, v);
      return;
    }
    float buf[8];
    _mm256_storeu_ps(buf, v);
    std::memcpy(p, buf, static_cast<size_t>(n) * sizeof(float));
  }
  static F load_f32(const float* p, int n) {
    if (n == kLanes) return _mm256_loadu_ps(p);
    float buf[8] = {};
    std::memcpy(buf, p, static_cast<size_t>(n) * sizeof(float));
    return _mm256_loadu_ps(buf);
  }
};
#endif

constexpr int kL = QVec::kLanes;

// A K block after the first adds to a tile of the split-K accumulator, which
// was last touched a whole K block ago and is often out of L2: fetch it now so
// the loads after the loop do not stall.
template <int MR, int NV>
inline void prefetch_tile(const int32_t* acc, bool accumulate) {
  if (!accumulate) return;
  for (int i = 0; i < MR * NV * kL; i += 16) _mm_prefetch(reinterpret_cast<const char*>(acc + i), _MM_HINT_T0);
}

template <int MR, int NV>
inline void store_tile(QVec::I (&c)[MR][NV], int32_t* acc, bool accumulate) {
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      int32_t* p = acc + (i * NV + j) * kL;
      QVec::store(p, accumulate ? QVec::add(c[i][j], QVec::load(p)) : c[i][j]);
    }
}

#if defined(__AVX512VNNI__) || defined(__AVXVNNI__)
// kS8x4 weights: one 32-bit broadcast per row and group feeds NV vpdpbusd.
// kLinear: the broadcast side is the uint8 one (activations), the lanes int8.
template <int MR, int NV, bool kLinear = false>
void ukernel_dot(int64_t k4, const void* a_, const uint8_t* b, int32_t* acc, bool accumulate, const void* a_next) {
  const auto* a = static_cast<const int8_t*>(a_);
  const auto* an = static_cast<const char*>(a_next);
  QVec::I c[MR][NV];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) c[i][j] = QVec::zero();
  prefetch_tile<MR, NV>(acc, accumulate);
  for (int64_t g = 0; g < k4; ++g) {
    QVec::I bv[NV];
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) bv[j] = QVec::load(b + j * kL * 4);
    _mm_prefetch(reinterpret_cast<const char*>(b + 8 * NV * kL * 4), _MM_HINT_T0);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const QVec::I ai = QVec::set1(load_i32(a + 4 * i));
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) c[i][j] = kLinear ? QVec::dot(c[i][j], ai, bv[j]) : QVec::dot(c[i][j], bv[j], ai);
    }
    _mm_prefetch(an + g * MR * 4, _MM_HINT_T0);
    a += MR * 4;
    b += NV * kL * 4;
  }
  store_tile<MR, NV>(c, acc, accumulate);
}
#endif

// kS16x4 weights: per row and group, (w0, w2) and (w1, w3) broadcasts.
// kLinear: the lanes hold int8 weights, so their bytes are sign-extended.
template <int MR, int NV, bool kLinear = false>
void ukernel_madd(int64_t k4, const void* a_, const uint8_t* b, int32_t* acc, bool accumulate, const void* a_next) {
  const auto* a = static_cast<const int16_t*>(a_);
  const auto* an = static_cast<const char*>(a_next);
  QVec::I c[MR][NV];
#pragma GCC unroll 16
  for (int i = 0; i < MR; ++i)
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) c[i][j] = QVec::zero();
  prefetch_tile<MR, NV>(acc, accumulate);
  for (int64_t g = 0; g < k4; ++g) {
    QVec::I even[NV], odd[NV];
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      const QVec::I bv = QVec::load(b + j * kL * 4);
      even[j] = kLinear ? QVec::low_bytes_signed(bv) : QVec::low_bytes(bv);
      odd[j] = kLinear ? QVec::high_bytes_signed(bv) : QVec::high_bytes(bv);
    }
    _mm_prefetch(reinterpret_cast<const char*>(b + 8 * NV * kL * 4), _MM_HINT_T0);
#pragma GCC unroll 16
    for (int i = 0; i < MR; ++i) {
      const QVec::I w02 = QVec::set1(load_i32(a + 4 * i)), w13 = QVec::set1(load_i32(a + 4 * i + 2));
#pragma GCC unroll 4
      for (int j = 0; j < NV; ++j) {
        c[i][j] = QVec::add(c[i][j], QVec::madd16(even[j], w02));
        c[i][j] = QVec::add(c[i][j], QVec::madd16(odd[j], w13));
      }
    }
    _mm_prefetch(an + g * MR * 4 * static_cast<int64_t>(sizeof(int16_t)), _MM_HINT_T0);
    a += MR * 4;
    b += NV * kL * 4;
  }
  store_tile<MR, NV>(c, acc, accumulate);
}

// The epilogue of ref/qgemm_ref.h over one int32 tile, kL columns at a time.
void tile_epilogue(const int32_t* acc, int acc_ld, const int32_t* row_offset, int64_t row0, int64_t col0, int m,
                   int n, const QgemmEpilogue& ep) {
  // The driver's next tile is the next m rows of the same columns. Its
  // residual rows (the block input, written long before and out of L2) miss
  // the caches and stalled this loop: fetch them during the next kernel call.
  if (ep.residual != nullptr && ep.out == QOutType::kU8)
    for (int i = 0; i < m; ++i) {
      const uint8_t* next = ep.residual + (row0 + m + i) * ep.ld_residual + col0;
      _mm_prefetch(reinterpret_cast<const char*>(next), _MM_HINT_T0);
      _mm_prefetch(reinterpret_cast<const char*>(next + n - 1), _MM_HINT_T0);
    }
  for (int i = 0; i < m; ++i) {
    const int64_t r = row0 + i;
    const QVec::I off = QVec::set1(row_offset[i]);
    const QVec::F sc = QVec::set1f(ep.scale[r]);
    const QVec::F bi = QVec::set1f(ep.bias != nullptr ? ep.bias[r] : 0.f);
    const int32_t* a = acc + static_cast<int64_t>(i) * acc_ld;
    if (ep.out == QOutType::kU8) {
      const QVec::F lo = QVec::set1f(static_cast<float>(ep.out_min - ep.out_zp));
      const QVec::F hi = QVec::set1f(static_cast<float>(ep.out_max - ep.out_zp));
      const QVec::I zp = QVec::set1(ep.out_zp), rzp = QVec::set1(ep.res_zp);
      const QVec::F rs = QVec::set1f(ep.res_scale);
      uint8_t* out = static_cast<uint8_t*>(ep.c) + r * ep.ldc + col0;
      const uint8_t* res = ep.residual != nullptr ? ep.residual + r * ep.ld_residual + col0 : nullptr;
      for (int j = 0; j < n; j += kL) {
        const int len = std::min(kL, n - j);
        QVec::F v = QVec::mul(QVec::cvt(QVec::add(QVec::load(a + j), off)), sc);
        v = QVec::addf(v, bi);
        if (res != nullptr) {
          const QVec::F rv = QVec::mul(QVec::cvt(QVec::sub(QVec::load_u8(res + j, len), rzp)), rs);
          v = QVec::addf(v, rv);
        }
        v = QVec::min(QVec::max(v, lo), hi);
        QVec::store_u8(out + j, QVec::add(QVec::cvt_nearest(v), zp), len);
      }
    } else {
      float* out = static_cast<float*>(ep.c) + r * ep.ldc + col0;
      const QVec::F zero = QVec::set1f(0.f);
      for (int j = 0; j < n; j += kL) {
        const int len = std::min(kL, n - j);
        QVec::F v = QVec::mul(QVec::cvt(QVec::add(QVec::load(a + j), off)), sc);
        v = QVec::addf(v, bi);
        if (ep.relu) v = QVec::max(v, zero);
        QVec::store_f32(out + j, v, len);
      }
    }
  }
}

// The linear form's epilogue: correction, scale and bias per column.
void tile_epilogue_cols(const int32_t* acc, int acc_ld, const int32_t* col_offset, int64_t row0, int64_t col0, int m,
                        int n, const QgemmEpilogue& ep) {
  const bool u8 = ep.out == QOutType::kU8;
  const QVec::F lo = QVec::set1f(static_cast<float>(ep.out_min - ep.out_zp));
  const QVec::F hi = QVec::set1f(static_cast<float>(ep.out_max - ep.out_zp));
  const QVec::I zp = QVec::set1(ep.out_zp), rzp = QVec::set1(ep.res_zp);
  const QVec::F rs = QVec::set1f(ep.res_scale), zero = QVec::set1f(0.f);
  for (int j = 0; j < n; j += kL) {
    const int len = std::min(kL, n - j);
    const QVec::I off = QVec::load(col_offset + j);
    const QVec::F sc = QVec::load_f32(ep.scale + col0 + j, len);
    const QVec::F bi = ep.bias != nullptr ? QVec::load_f32(ep.bias + col0 + j, len) : zero;
    for (int i = 0; i < m; ++i) {
      const int64_t r = row0 + i;
      QVec::F v = QVec::mul(QVec::cvt(QVec::add(QVec::load(acc + static_cast<int64_t>(i) * acc_ld + j), off)), sc);
      v = QVec::addf(v, bi);
      if (u8) {
        if (ep.residual != nullptr) {
          const uint8_t* res = ep.residual + r * ep.ld_residual + col0 + j;
          v = QVec::addf(v, QVec::mul(QVec::cvt(QVec::sub(QVec::load_u8(res, len), rzp)), rs));
        }
        v = QVec::min(QVec::max(v, lo), hi);
        QVec::store_u8(static_cast<uint8_t*>(ep.c) + r * ep.ldc + col0 + j, QVec::add(QVec::cvt_nearest(v), zp), len);
      } else {
        if (ep.relu) v = QVec::max(v, zero);
        QVec::store_f32(static_cast<float*>(ep.c) + r * ep.ldc + col0 + j, v, len);
      }
    }
  }
}

}  // namespace
}  // namespace synet
