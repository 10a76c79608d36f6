#include "ref/sgemm_ref.h"

namespace synet {

namespace {

constexpr int kRefMr = 4;
constexpr int kRefNr = 16;

void ukernel_ref(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n, bool accumulate,
                 const SgemmTileEpilogue* ep, const float* /*a_next: the reference fetches nothing ahead*/) {
  float acc[kRefMr * kRefNr] = {};
  for (int64_t k = 0; k < kc; ++k) {
    for (int i = 0; i < kRefMr; ++i)
      for (int j = 0; j < kRefNr; ++j) acc[i * kRefNr + j] += a[i] * b[j];
    a += kRefMr;
    b += kRefNr;
  }
  sgemm_store_tile(acc, kRefNr, c, ldc, m, n, accumulate, ep);
}

}  // namespace

void sgemm_ref(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* b, int64_t ldb, float* c,
               int64_t ldc, const SgemmEpilogue& ep) {
  for (int64_t i = 0; i < m; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      float acc = 0.f;
      for (int64_t p = 0; p < k; ++p) acc += a[i * lda + p] * b[p * ldb + j];
      if (ep.row_bias != nullptr) acc += ep.row_bias[i];
      if (ep.col_bias != nullptr) acc += ep.col_bias[j];
      if (ep.residual != nullptr) acc += ep.residual[i * ep.ld_residual + j];
      c[i * ldc + j] = sgemm_activate(ep.act, ep.clip_min, ep.clip_max, acc);
    }
  }
}

const SgemmUkernel& sgemm_ukernel_ref() {
  static const SgemmUkernel k{ukernel_ref, kRefMr, kRefNr, "gemm_f32_4x16__scalar"};
  return k;
}

void sgemm_store_tile(const float* tile, int tile_ld, float* c, int64_t ldc, int m, int n, bool accumulate,
                      const SgemmTileEpilogue* ep) {
  for (int i = 0; i < m; ++i) {
    float* cr = c + i * ldc;
    const float* tr = tile + i * tile_ld;
    for (int j = 0; j < n; ++j) {
      float v = tr[j];
      if (accumulate) v += cr[j];
      if (ep != nullptr) {
        if (ep->row_bias != nullptr) v += ep->row_bias[i];
        if (ep->col_bias != nullptr) v += ep->col_bias[j];
        if (ep->residual != nullptr) v += ep->residual[i * ep->ld_residual + j];
        v = sgemm_activate(ep->act, ep->clip_min, ep->clip_max, v);
      }
      cr[j] = v;
    }
  }
}

}  // namespace synet
