// Scalar INT8 GEMM: the triple loop, the requantising epilogue and the
// portable micro-kernel. Built with -ffp-contract=off (see CMakeLists.txt):
// the float steps of the epilogue must not fuse, or aarch64 (FMA in its
// baseline) would round differently from x86 and from the SIMD kernels.
#include "ref/qgemm_ref.h"

#include <cstring>
#include <type_traits>
#include <vector>

namespace synet {

namespace {

constexpr int kMr = 4;
constexpr int kNr = 16;

// kLinear: A holds uint8 activations, B int8 weights (ref/qgemm_ref.h).
template <bool kLinear>
void ukernel_4x16(int64_t k4, const void* a_, const uint8_t* b_, int32_t* acc, bool accumulate,
                  const void* /*a_next: the reference fetches nothing ahead*/) {
  using AT = std::conditional_t<kLinear, uint8_t, int8_t>;
  using BT = std::conditional_t<kLinear, int8_t, uint8_t>;
  const auto* a = static_cast<const AT*>(a_);
  const auto* b = reinterpret_cast<const BT*>(b_);
  int32_t t[kMr][kNr] = {};
  for (int64_t g = 0; g < k4; ++g) {
    for (int i = 0; i < kMr; ++i)
      for (int j = 0; j < kNr; ++j) {
        int32_t s = 0;
        for (int q = 0; q < 4; ++q) s += static_cast<int32_t>(a[i * 4 + q]) * static_cast<int32_t>(b[j * 4 + q]);
        t[i][j] += s;
      }
    a += kMr * 4;
    b += kNr * 4;
  }
  for (int i = 0; i < kMr; ++i)
    for (int j = 0; j < kNr; ++j) acc[i * kNr + j] = (accumulate ? acc[i * kNr + j] : 0) + t[i][j];
}

}  // namespace

void qgemm_epilogue_ref(const int32_t* acc, int64_t acc_ld, int64_t row0, int64_t col0, int64_t m, int64_t n,
                        const QgemmEpilogue& ep) {
  for (int64_t i = 0; i < m; ++i) {
    const int64_t r = row0 + i;
    const float scale = ep.scale[r];
    const float bias = ep.bias != nullptr ? ep.bias[r] : 0.f;
    for (int64_t j = 0; j < n; ++j) {
      const int32_t a = acc[i * acc_ld + j];
      const int64_t c = col0 + j;
      if (ep.out == QOutType::kU8) {
        const int32_t res = ep.residual != nullptr ? ep.residual[r * ep.ld_residual + c] : 0;
        static_cast<uint8_t*>(ep.c)[r * ep.ldc + c] = qgemm_requant_u8(a, scale, bias, ep, res);
      } else {
        static_cast<float*>(ep.c)[r * ep.ldc + c] = qgemm_dequant_f32(a, scale, bias, ep.relu);
      }
    }
  }
}

void qgemm_tile_epilogue_ref(const int32_t* acc, int acc_ld, const int32_t* row_offset, int64_t row0, int64_t col0,
                             int m, int n, const QgemmEpilogue& ep) {
  int32_t row[256];
  for (int i = 0; i < m; ++i) {
    for (int64_t j0 = 0; j0 < n; j0 += 256) {
      const int len = static_cast<int>(n - j0 < 256 ? n - j0 : 256);
      for (int j = 0; j < len; ++j) row[j] = acc[i * acc_ld + j0 + j] + row_offset[i];
      qgemm_epilogue_ref(row, 0, row0 + i, col0 + j0, 1, len, ep);
    }
  }
}

void qgemm_tile_epilogue_cols_ref(const int32_t* acc, int acc_ld, const int32_t* col_offset, int64_t row0,
                                  int64_t col0, int m, int n, const QgemmEpilogue& ep) {
  for (int i = 0; i < m; ++i) {
    const int64_t r = row0 + i;
    for (int j = 0; j < n; ++j) {
      const int64_t c = col0 + j;
      const int32_t a = acc[i * acc_ld + j] + col_offset[j];
      const float scale = ep.scale[c], bias = ep.bias != nullptr ? ep.bias[c] : 0.f;
      if (ep.out == QOutType::kU8) {
        const int32_t res = ep.residual != nullptr ? ep.residual[r * ep.ld_residual + c] : 0;
        static_cast<uint8_t*>(ep.c)[r * ep.ldc + c] = qgemm_requant_u8(a, scale, bias, ep, res);
      } else {
        static_cast<float*>(ep.c)[r * ep.ldc + c] = qgemm_dequant_f32(a, scale, bias, ep.relu);
      }
    }
  }
}

void qlinear_ref(int64_t t, int64_t f, int64_t k, const uint8_t* x, int64_t ldx, int32_t x_zp, const int8_t* w,
                 int64_t ldw, const QgemmEpilogue& ep) {
  const int32_t zero = 0;
  for (int64_t i = 0; i < t; ++i)
    for (int64_t j = 0; j < f; ++j) {
      int32_t s = 0;
      for (int64_t p = 0; p < k; ++p) s += (static_cast<int32_t>(x[i * ldx + p]) - x_zp) * w[j * ldw + p];
      qgemm_tile_epilogue_cols_ref(&s, 0, &zero, i, j, 1, 1, ep);
    }
}

void qgemm_ref(int64_t m, int64_t n, int64_t k, const int8_t* w, int64_t ldw, const uint8_t* b, int64_t ldb,
               bool trans_b, int32_t b_zp, const QgemmEpilogue& ep) {
  std::vector<int32_t> acc(static_cast<size_t>(n));
  for (int64_t i = 0; i < m; ++i) {
    for (int64_t j = 0; j < n; ++j) {
      int32_t s = 0;
      for (int64_t p = 0; p < k; ++p) {
        const int32_t bv = trans_b ? b[j * ldb + p] : b[p * ldb + j];
        s += static_cast<int32_t>(w[i * ldw + p]) * (bv - b_zp);
      }
      acc[static_cast<size_t>(j)] = s;
    }
    qgemm_epilogue_ref(acc.data(), 0, i, 0, 1, n, ep);
  }
}

const QgemmUkernel& qgemm_ukernel_ref() {
  static const QgemmUkernel uk{ukernel_4x16<false>, qgemm_tile_epilogue_ref,
                               kMr,
                               kNr,
                               QgemmALayout::kS8x4,
                               0,
                               "qgemm_u8s8_4x16__scalar",
                               ukernel_4x16<true>,
                               qgemm_tile_epilogue_cols_ref};
  return uk;
}

}  // namespace synet
