// gemm_f32_6x16__avx2: 6 rows x 2 ymm columns = 12 ymm accumulators, 2 for
// the B row, 1 for the broadcast A value (15 of 16 registers). Per k: 2 B
// loads + 6 broadcasts feed 12 FMAs. Edge tiles go through a stack tile and
// the scalar store in ref/sgemm_ref.cpp.
#include <immintrin.h>

#include "common/sgemm.h"
#include "common/ukernel_rows.h"

namespace synet {

namespace {

constexpr int kMr = 6;
constexpr int kNr = 16;

inline __m256 activate(__m256 v, const SgemmTileEpilogue& ep) {
  switch (ep.act) {
    case ConvActivation::kNone: return v;
    case ConvActivation::kRelu: return _mm256_max_ps(v, _mm256_setzero_ps());
    case ConvActivation::kClip:
      return _mm256_min_ps(_mm256_max_ps(v, _mm256_set1_ps(ep.clip_min)), _mm256_set1_ps(ep.clip_max));
    case ConvActivation::kHardSwish: {
      const __m256 t = _mm256_min_ps(_mm256_max_ps(_mm256_add_ps(v, _mm256_set1_ps(3.f)), _mm256_setzero_ps()),
                                     _mm256_set1_ps(6.f));
      return _mm256_div_ps(_mm256_mul_ps(v, t), _mm256_set1_ps(6.f));
    }
  }
  return v;
}

// The k loop for the first R rows (R = kMr for interior tiles): an edge
// tile of m < kMr rows (49 pixels of a 7x7 map: 8 panels of 6 and one of 1)
// runs only its rows' FMAs. The rows computed see the same FMAs in the same
// order, so results do not change.
// lda: A's k step, kMr for a packed panel (see ukernel_6x16_strided_a).
template <int R>
inline void accumulate_rows(int64_t kc, const float* a, const float* b, __m256 (&acc)[kMr][2], const float* a_next,
                            int64_t lda = kMr) {
#pragma GCC unroll 4
  for (int64_t k = 0; k < kc; ++k) {
    const __m256 b0 = _mm256_loadu_ps(b), b1 = _mm256_loadu_ps(b + 8);
#pragma GCC unroll 6
    for (int i = 0; i < R; ++i) {
      const __m256 ai = _mm256_broadcast_ss(a + i);
      acc[i][0] = _mm256_fmadd_ps(ai, b0, acc[i][0]);
      acc[i][1] = _mm256_fmadd_ps(ai, b1, acc[i][1]);
    }
    _mm_prefetch(reinterpret_cast<const char*>(a_next + k * kMr), _MM_HINT_T0);
    a += lda;
    b += kNr;
  }
}

// A at a k stride of lda (SgemmUkernel::fn_strided_a), else as ukernel_6x16.
void ukernel_6x16_lda(int64_t kc, const float* a, int64_t lda, const float* b, float* c, int64_t ldc, int m, int n,
                      bool accumulate, const SgemmTileEpilogue* ep, const float* a_next) {
  __m256 acc[kMr][2];
#pragma GCC unroll 6
  for (int i = 0; i < kMr; ++i) acc[i][0] = acc[i][1] = _mm256_setzero_ps();
  with_live_rows<kMr>(m, [&](auto rows) { accumulate_rows<decltype(rows)::value>(kc, a, b, acc, a_next, lda); });
  if (m == kMr && n == kNr) {
#pragma GCC unroll 6
    for (int i = 0; i < kMr; ++i) {
      float* cr = c + i * ldc;
#pragma GCC unroll 2
      for (int j = 0; j < 2; ++j) {
        __m256 v = acc[i][j];
        if (accumulate) v = _mm256_add_ps(v, _mm256_loadu_ps(cr + 8 * j));
        if (ep != nullptr) {
          if (ep->row_bias != nullptr) v = _mm256_add_ps(v, _mm256_set1_ps(ep->row_bias[i]));
          if (ep->col_bias != nullptr) v = _mm256_add_ps(v, _mm256_loadu_ps(ep->col_bias + 8 * j));
          if (ep->residual != nullptr)
            v = _mm256_add_ps(v, _mm256_loadu_ps(ep->residual + i * ep->ld_residual + 8 * j));
          v = activate(v, *ep);
        }
        _mm256_storeu_ps(cr + 8 * j, v);
      }
    }
    return;
  }
  alignas(32) float tile[kMr * kNr];
#pragma GCC unroll 6
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < 2; ++j) _mm256_store_ps(tile + i * kNr + 8 * j, acc[i][j]);
  sgemm_store_tile(tile, kNr, c, ldc, m, n, accumulate, ep);
}

void ukernel_6x16(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n, bool accumulate,
                  const SgemmTileEpilogue* ep, const float* a_next) {
  ukernel_6x16_lda(kc, a, kMr, b, c, ldc, m, n, accumulate, ep, a_next);
}

}  // namespace

const SgemmUkernel& sgemm_ukernel_avx2() {
  static const SgemmUkernel k{ukernel_6x16, kMr, kNr, "gemm_f32_6x16__avx2", nullptr, ukernel_6x16_lda};
  return k;
}

}  // namespace synet
