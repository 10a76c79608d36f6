// INT8 GEMM contract shared by the reference and every optimized kernel.
//
// Scheme (issue 6): weights W are int8, symmetric per output row (channel) m;
// activations B are uint8 per tensor with a zero point zb; products are summed
// exactly in int32:
//     acc[m][n] = sum_k W[m][k] * (int(B[k][n]) - zb)
// (|acc| must stay below 2^31: K <= 66 000 always does, 255 * 128 * K).
//
// Requantisation (u8 output, scale[m] = w_scale[m] * in_scale / out_scale,
// bias[m] = fp32 bias / out_scale, residual r with its own zero point), every
// step one IEEE float operation with round-to-nearest-even, in this order and
// never fused into an FMA (the q* files are built with -ffp-contract=off):
//     v = float(acc) * scale[m]
//     v = v + bias[m]                                  (0.f when no bias)
//     v = v + float(int(r[m][n]) - res_zp) * res_scale (only with a residual)
//     v = min(max(v, float(out_min - out_zp)), float(out_max - out_zp))
//     q = int(nearbyint(v)) + out_zp                   (in [out_min, out_max])
// ReLU is out_min = out_zp (a clamp of the output range). Clamping before the
// rounding equals clamping after it (rounding is monotonic and the bounds are
// integers) and keeps the float->int conversion in range on every ISA.
//
// FP32 output (the edge of an FP32 island; scale[m] = w_scale[m] * in_scale):
//     y = float(acc) * scale[m];  y = y + bias[m];  if relu: y = y > 0 ? y : 0
//
// Linear form (common/qlinear.h): Y[t][f] = requant(sum_k (X[t][k] - zx) * W[f][k])
// with token-major uint8 X, int8 W [F, K]; the same arithmetic with the
// per-channel index f being the column: scale[f], bias[f].
//
// This header also fixes the micro-kernel ABI (see QgemmUkernel) so the
// portable micro-kernel here and the SIMD ones are interchangeable.
#pragma once

#include <cmath>
#include <cstdint>

namespace synet {

class ThreadPool;

enum class QOutType : uint8_t { kU8, kF32 };

struct QgemmEpilogue {
  QOutType out = QOutType::kU8;
  void* c = nullptr;  // uint8_t or float [M, ldc]
  int64_t ldc = 0;
  const float* scale = nullptr;  // [M], required
  const float* bias = nullptr;   // [M] or nullptr (adds 0.f)
  int32_t out_zp = 0;            // u8 output only
  int32_t out_min = 0, out_max = 255;
  bool relu = false;  // f32 output only
  // Optional residual (u8 output only): [M, ld_residual] uint8, must not alias c.
  const uint8_t* residual = nullptr;
  int64_t ld_residual = 0;
  int32_t res_zp = 0;
  float res_scale = 0.f;
};

// The requantisation of one accumulator, exactly as defined above.
inline uint8_t qgemm_requant_u8(int32_t acc, float scale, float bias, const QgemmEpilogue& ep, int32_t residual) {
  float v = static_cast<float>(acc) * scale;
  v = v + bias;
  if (ep.residual != nullptr) {
    const float r = static_cast<float>(residual - ep.res_zp) * ep.res_scale;
    v = v + r;
  }
  const float lo = static_cast<float>(ep.out_min - ep.out_zp), hi = static_cast<float>(ep.out_max - ep.out_zp);
  v = v < lo ? lo : v;
  v = v > hi ? hi : v;
  return static_cast<uint8_t>(static_cast<int32_t>(std::nearbyint(v)) + ep.out_zp);
}

inline float qgemm_dequant_f32(int32_t acc, float scale, float bias, bool relu) {
  float y = static_cast<float>(acc) * scale;
  y = y + bias;
  return relu ? (y > 0.f ? y : 0.f) : y;
}

// Applies the epilogue to acc[i][j] = acc[i * acc_ld + j] for row i of the
// matrix (row0 + i) and column (col0 + j), i < m, j < n. Plain scalar code:
// the reference for the SIMD epilogues, used by the portable micro-kernel.
void qgemm_epilogue_ref(const int32_t* acc, int64_t acc_ld, int64_t row0, int64_t col0, int64_t m, int64_t n,
                        const QgemmEpilogue& ep);

// The linear form's triple loop: X [T, ldx] uint8 with zero point x_zp,
// W [F, ldw] int8; ep.c is [T, ldc], ep.scale / ep.bias are per column f.
void qlinear_ref(int64_t t, int64_t f, int64_t k, const uint8_t* x, int64_t ldx, int32_t x_zp, const int8_t* w,
                 int64_t ldw, const QgemmEpilogue& ep);

// Straightforward triple loop: the ground truth for tests and the model the
// packed driver follows. W [M, ldw] int8, B [K, ldb] uint8 (element (k, n) at
// b[k * ldb + n], or b[n * ldb + k] when trans_b).
void qgemm_ref(int64_t m, int64_t n, int64_t k, const int8_t* w, int64_t ldw, const uint8_t* b, int64_t ldb,
               bool trans_b, int32_t b_zp, const QgemmEpilogue& ep);

// ---- micro-kernel ABI ----
// Packed A panel (weights, MR rows, k in groups of 4, zero past K and M):
//   kS8x4:  [K4][MR][4] int8, the 4 consecutive k of a row together;
//   kS16x4: [K4][MR][4] int16 in the order w0, w2, w1, w3 (for pmaddwd: the
//           even k pair and the odd k pair of a group each fill one int32).
// Packed B panel (activations, NR columns): [K4][NR][4] bytes, the 4
// consecutive k of a column together, each byte B ^ b_xor (0x80 turns u8 into
// s8 for sdot, i.e. B - 128; the driver corrects with the weight row sums).
// fn computes the MR x NR tile of int32 sums over k4 groups into acc (row
// stride NR), adding what acc holds when `accumulate`. a_next is prefetched
// along the k loop (one group step per k4): the driver's next A panel, or
// this call's own when there is none worth fetching (never null).
enum class QgemmALayout : uint8_t { kS8x4, kS16x4 };

using QgemmUkernelFn = void (*)(int64_t k4, const void* a, const uint8_t* b, int32_t* acc, bool accumulate,
                                const void* a_next);
// Epilogue over an MR x NR int32 tile: adds row_offset[i] (the zero-point
// correction), then requantises into the m x n corner at (row0, col0) of ep.c.
using QgemmTileEpilogueFn = void (*)(const int32_t* acc, int acc_ld, const int32_t* row_offset, int64_t row0,
                                     int64_t col0, int m, int n, const QgemmEpilogue& ep);

// The linear form swaps the roles: the A panel holds uint8 activations (in
// the same layouts, zero-extended for kS16x4, XOR b_xor as B would be) and
// the B panel int8 weights; fn_linear computes the same tile sums, and
// epilogue_linear takes the correction and scale / bias per column.
// Packs the B panel of a stride-1 convolution straight from the image
// (ref/qwindow_ref.h); a set that has one sets QgemmUkernel::pack_window.
struct QgemmWindowB;
using QgemmWindowPackFn = void (*)(const QgemmWindowB& b, int64_t col0, int64_t k0, int64_t kc, int nr,
                                   uint8_t b_xor, uint8_t* dst);

struct QgemmUkernel {
  QgemmUkernelFn fn = nullptr;
  QgemmTileEpilogueFn epilogue = nullptr;
  int mr = 0, nr = 0;
  QgemmALayout a_layout = QgemmALayout::kS8x4;
  uint8_t b_xor = 0;  // 0 or 0x80 (then B is read as int8 B - 128)
  const char* name = "";  // qgemm_u8s8_<MR>x<NR>__<isa>
  QgemmUkernelFn fn_linear = nullptr;
  QgemmTileEpilogueFn epilogue_linear = nullptr;
  QgemmWindowPackFn pack_window = nullptr;  // nullptr: the driver gathers rows, then interleaves
  // A narrower kernel (same MR and layouts, NR = nr_tail) for the last N
  // panel when at most nr_tail of its columns are real: a 7x7 map has 49
  // pixels, one full 48-wide panel and one of a single pixel.
  QgemmUkernelFn fn_tail = nullptr;
  int nr_tail = 0;
};

// Portable micro-kernel (4 x 16, kS8x4), the model for the SIMD kernels.
const QgemmUkernel& qgemm_ukernel_ref();

// The scalar epilogues in QgemmTileEpilogueFn form (SIMD sets may use them).
void qgemm_tile_epilogue_cols_ref(const int32_t* acc, int acc_ld, const int32_t* col_offset, int64_t row0,
                                  int64_t col0, int m, int n, const QgemmEpilogue& ep);
void qgemm_tile_epilogue_ref(const int32_t* acc, int acc_ld, const int32_t* row_offset, int64_t row0, int64_t col0,
                             int m, int n, const QgemmEpilogue& ep);

}  // namespace synet
