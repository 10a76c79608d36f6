// gemm_f32_8x48__avx512: 8 rows x 3 zmm columns = 24 zmm accumulators, 3 for
// the B row, 1 for the broadcast A value (28 of 32 registers). Per k: 3 B
// loads + 8 broadcasts feed 24 FMAs, so the two FMA pipes, not the loads, set
// the pace. 8 x 48 also divides our common shapes (M = 256 channels, N = 768 /
// 3072 / 1200) with no or little edge waste. Edge tiles (m < 8 or n < 48) are
// stored with column masks (store_acc), in the reference's epilogue order.
#include <immintrin.h>

#include "common/sgemm.h"
#include "common/ukernel_rows.h"

namespace synet {

namespace {

constexpr int kMr = 8;
constexpr int kNr = 48;

// GCC 12's unmasked _mm512_min_ps / _mm512_max_ps trip -Wmaybe-uninitialized
// on their internal undefined source; the zero-masked forms with a full mask
// are the same instruction without it.
inline __m512 vmax(__m512 a, __m512 b) { return _mm512_maskz_max_ps(static_cast<__mmask16>(0xFFFF), a, b); }
inline __m512 vmin(__m512 a, __m512 b) { return _mm512_maskz_min_ps(static_cast<__mmask16>(0xFFFF), a, b); }

inline __m512 activate(__m512 v, const SgemmTileEpilogue& ep) {
  switch (ep.act) {
    case ConvActivation::kNone: return v;
    case ConvActivation::kRelu: return vmax(v, _mm512_setzero_ps());
    case ConvActivation::kClip:
      return vmin(vmax(v, _mm512_set1_ps(ep.clip_min)), _mm512_set1_ps(ep.clip_max));
    case ConvActivation::kHardSwish: {
      const __m512 t = vmin(vmax(_mm512_add_ps(v, _mm512_set1_ps(3.f)), _mm512_setzero_ps()),
                                     _mm512_set1_ps(6.f));
      return _mm512_div_ps(_mm512_mul_ps(v, t), _mm512_set1_ps(6.f));
    }
  }
  return v;
}

// Stores the top-left m x n of an MR x 16*NV accumulator tile into C, with
// the epilogue in the reference's order (C, row bias, column bias,
// residual, activation). Full tiles use plain loads and stores; edge tiles
// mask off the columns past n and skip the rows past m, so they need no
// stack tile and no scalar store.
template <int MR, int NV, bool kFull>
inline void store_acc(const __m512 (&acc)[MR][NV], float* c, int64_t ldc, int m, int n, bool accumulate,
                      const SgemmTileEpilogue* ep) {
  __mmask16 mask[NV];
#pragma GCC unroll 4
  for (int j = 0; j < NV; ++j) {
    const int cols = n - 16 * j;
    mask[j] = kFull || cols >= 16 ? static_cast<__mmask16>(0xFFFF)
                                  : static_cast<__mmask16>(cols > 0 ? (1u << cols) - 1u : 0u);
  }
  auto load = [&](const float* p, __mmask16 k) { return kFull ? _mm512_loadu_ps(p) : _mm512_maskz_loadu_ps(k, p); };
#pragma GCC unroll 12
  for (int i = 0; i < MR; ++i) {
    if (!kFull && i >= m) break;
    float* cr = c + i * ldc;
#pragma GCC unroll 4
    for (int j = 0; j < NV; ++j) {
      const __mmask16 k = mask[j];
      if (!kFull && k == 0) break;
      __m512 v = acc[i][j];
      if (accumulate) v = _mm512_add_ps(v, load(cr + 16 * j, k));
      if (ep != nullptr) {
        if (ep->row_bias != nullptr) v = _mm512_add_ps(v, _mm512_set1_ps(ep->row_bias[i]));
        if (ep->col_bias != nullptr) v = _mm512_add_ps(v, load(ep->col_bias + 16 * j, k));
        if (ep->residual != nullptr) v = _mm512_add_ps(v, load(ep->residual + i * ep->ld_residual + 16 * j, k));
        v = activate(v, *ep);
      }
      if (kFull) {
        _mm512_storeu_ps(cr + 16 * j, v);
      } else {
        _mm512_mask_storeu_ps(cr + 16 * j, k, v);
      }
    }
  }
}

template <int MR, int NV>
inline void store_tile(const __m512 (&acc)[MR][NV], float* c, int64_t ldc, int m, int n, bool accumulate,
                       const SgemmTileEpilogue* ep) {
  if (m == MR && n == 16 * NV) {
    store_acc<MR, NV, true>(acc, c, ldc, m, n, accumulate, ep);
  } else {
    store_acc<MR, NV, false>(acc, c, ldc, m, n, accumulate, ep);
  }
}

// The k loop for the first R rows of the tile (R = MR for interior tiles,
// fewer for edge tiles: common/ukernel_rows.h). The rows computed see the
// same FMAs in the same order, so results are unchanged.
// lda: the k step of A, MR for a packed panel; the strided kernels below
// pass an image's row stride and still prefetch a_next MR floats per k.
template <int R, int MR, int NV>
inline void accumulate_rows(int64_t kc, const float* a, const float* b, __m512 (&acc)[MR][NV], const float* a_next,
                            int64_t lda = MR) {
#pragma GCC unroll 2
  for (int64_t k = 0; k < kc; ++k) {
    __m512 bv[NV];
#pragma GCC unroll 3
    for (int j = 0; j < NV; ++j) bv[j] = _mm512_loadu_ps(b + 16 * j);
    _mm_prefetch(reinterpret_cast<const char*>(b + 8 * 16 * NV), _MM_HINT_T0);
#pragma GCC unroll 12
    for (int i = 0; i < R; ++i) {
      const __m512 ai = _mm512_set1_ps(a[i]);
#pragma GCC unroll 3
      for (int j = 0; j < NV; ++j) acc[i][j] = _mm512_fmadd_ps(ai, bv[j], acc[i][j]);
    }
    _mm_prefetch(reinterpret_cast<const char*>(a_next + k * MR), _MM_HINT_T0);
    a += lda;
    b += 16 * NV;
  }
}

void ukernel_8x48(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n, bool accumulate,
                  const SgemmTileEpilogue* ep, const float* a_next) {
  __m512 acc[kMr][3];
#pragma GCC unroll 8
  for (int i = 0; i < kMr; ++i) acc[i][0] = acc[i][1] = acc[i][2] = _mm512_setzero_ps();
  with_live_rows<kMr>(m, [&](auto rows) { accumulate_rows<decltype(rows)::value>(kc, a, b, acc, a_next); });
  store_tile<kMr, 3>(acc, c, ldc, m, n, accumulate, ep);
}

void ukernel_8x48_strided_a(int64_t kc, const float* a, int64_t lda, const float* b, float* c, int64_t ldc, int m,
                            int n, bool accumulate, const SgemmTileEpilogue* ep, const float* a_next) {
  __m512 acc[kMr][3];
#pragma GCC unroll 8
  for (int i = 0; i < kMr; ++i) acc[i][0] = acc[i][1] = acc[i][2] = _mm512_setzero_ps();
  with_live_rows<kMr>(m, [&](auto rows) { accumulate_rows<decltype(rows)::value>(kc, a, b, acc, a_next, lda); });
  store_tile<kMr, 3>(acc, c, ldc, m, n, accumulate, ep);
}

// A raw activation panel of 8 rows as [k][8], 8 k at a time by an 8 x 8
// register transpose (unpack, shuffle, 128-bit permute) instead of the
// portable loop's 64 scalar moves; each thread packs all of A for its share
// of N, 5 % of a ViT linear layer's time on two threads.
void pack_a_8(const float* a, int64_t lda, int64_t kc, float* d) {
  int64_t p = 0;
  for (; p + 8 <= kc; p += 8) {
    __m256 r[8];
#pragma GCC unroll 8
    for (int i = 0; i < 8; ++i) r[i] = _mm256_loadu_ps(a + i * lda + p);
    const __m256 t0 = _mm256_unpacklo_ps(r[0], r[1]), t1 = _mm256_unpackhi_ps(r[0], r[1]);
    const __m256 t2 = _mm256_unpacklo_ps(r[2], r[3]), t3 = _mm256_unpackhi_ps(r[2], r[3]);
    const __m256 t4 = _mm256_unpacklo_ps(r[4], r[5]), t5 = _mm256_unpackhi_ps(r[4], r[5]);
    const __m256 t6 = _mm256_unpacklo_ps(r[6], r[7]), t7 = _mm256_unpackhi_ps(r[6], r[7]);
    const __m256 u0 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(1, 0, 1, 0));
    const __m256 u1 = _mm256_shuffle_ps(t0, t2, _MM_SHUFFLE(3, 2, 3, 2));
    const __m256 u2 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(1, 0, 1, 0));
    const __m256 u3 = _mm256_shuffle_ps(t1, t3, _MM_SHUFFLE(3, 2, 3, 2));
    const __m256 u4 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(1, 0, 1, 0));
    const __m256 u5 = _mm256_shuffle_ps(t4, t6, _MM_SHUFFLE(3, 2, 3, 2));
    const __m256 u6 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(1, 0, 1, 0));
    const __m256 u7 = _mm256_shuffle_ps(t5, t7, _MM_SHUFFLE(3, 2, 3, 2));
    float* o = d + p * 8;
    _mm256_storeu_ps(o + 0, _mm256_permute2f128_ps(u0, u4, 0x20));
    _mm256_storeu_ps(o + 8, _mm256_permute2f128_ps(u1, u5, 0x20));
    _mm256_storeu_ps(o + 16, _mm256_permute2f128_ps(u2, u6, 0x20));
    _mm256_storeu_ps(o + 24, _mm256_permute2f128_ps(u3, u7, 0x20));
    _mm256_storeu_ps(o + 32, _mm256_permute2f128_ps(u0, u4, 0x31));
    _mm256_storeu_ps(o + 40, _mm256_permute2f128_ps(u1, u5, 0x31));
    _mm256_storeu_ps(o + 48, _mm256_permute2f128_ps(u2, u6, 0x31));
    _mm256_storeu_ps(o + 56, _mm256_permute2f128_ps(u3, u7, 0x31));
  }
  for (; p < kc; ++p)
    for (int i = 0; i < 8; ++i) d[p * 8 + i] = a[i * lda + p];
}

// gemm_f32_12x32__avx512, for narrow N (late ResNet stages: 7x7 = 49 or
// 14x14 = 196 pixels, where 48-wide panels would be half padding): 12 rows x
// 2 zmm = 24 accumulators. Per k: 2 B loads + 12 broadcasts feed 24 FMAs, a
// little more load traffic per FMA than 8x48, so the plan only picks it where
// it wastes clearly less (see sgemm_plan).
constexpr int kMrNarrow = 12;
constexpr int kNrNarrow = 32;

void ukernel_12x32(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n, bool accumulate,
                   const SgemmTileEpilogue* ep, const float* a_next) {
  __m512 acc[kMrNarrow][2];
#pragma GCC unroll 12
  for (int i = 0; i < kMrNarrow; ++i) acc[i][0] = acc[i][1] = _mm512_setzero_ps();
  with_live_rows<kMrNarrow>(m, [&](auto rows) { accumulate_rows<decltype(rows)::value>(kc, a, b, acc, a_next); });
  store_tile<kMrNarrow, 2>(acc, c, ldc, m, n, accumulate, ep);
}

void ukernel_12x32_strided_a(int64_t kc, const float* a, int64_t lda, const float* b, float* c, int64_t ldc, int m,
                             int n, bool accumulate, const SgemmTileEpilogue* ep, const float* a_next) {
  __m512 acc[kMrNarrow][2];
#pragma GCC unroll 12
  for (int i = 0; i < kMrNarrow; ++i) acc[i][0] = acc[i][1] = _mm512_setzero_ps();
  with_live_rows<kMrNarrow>(m, [&](auto rows) { accumulate_rows<decltype(rows)::value>(kc, a, b, acc, a_next, lda); });
  store_tile<kMrNarrow, 2>(acc, c, ldc, m, n, accumulate, ep);
}

}  // namespace

const SgemmUkernel& sgemm_ukernel_avx512_narrow() {
  static const SgemmUkernel k{ukernel_12x32, kMrNarrow, kNrNarrow, "gemm_f32_12x32__avx512", nullptr,
                              ukernel_12x32_strided_a};
  return k;
}

const SgemmUkernel& sgemm_ukernel_avx512() {
  static const SgemmUkernel k{ukernel_8x48, kMr, kNr, "gemm_f32_8x48__avx512", pack_a_8, ukernel_8x48_strided_a};
  return k;
}

}  // namespace synet
