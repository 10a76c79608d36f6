// FP32 GEMM contract shared by the reference and every optimized kernel:
//   C[M,N] = A[M,K] · B[K,N], row-major with leading dimensions, then the
//   epilogue  c = acc + row_bias[i] + col_bias[j] + residual[i, j];  c = act(c).
// (1x1 convolution maps row_bias to the conv bias; Gemm's broadcast C maps to
// col_bias or residual.)
//
// This header also fixes the micro-kernel ABI, so the portable micro-kernel
// here and the AVX2 / AVX-512 / NEON ones are interchangeable:
//   - A panel: kc x MR floats, k-major ([k][MR]); B panel: kc x NR ([k][NR]).
//     Rows/columns past the matrix edge are zero in the packed panels, so a
//     kernel always computes a full MR x NR tile and only masks the store.
//   - accumulate: add the tile to what C already holds (K blocks after the
//     first); ep != nullptr only on the last K block.
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"  // ConvActivation: the same fused activations as Conv

namespace synet {

struct SgemmEpilogue {
  const float* row_bias = nullptr;  // [M] or nullptr
  const float* col_bias = nullptr;  // [N] or nullptr
  const float* residual = nullptr;  // [M, ld_residual] or nullptr; must not alias C
  int64_t ld_residual = 0;
  ConvActivation act = ConvActivation::kNone;
  float clip_min = 0.f, clip_max = 0.f;
};

// The epilogue as one micro-kernel tile sees it: pointers already offset to
// the tile's first row / column.
struct SgemmTileEpilogue {
  const float* row_bias = nullptr;
  const float* col_bias = nullptr;
  const float* residual = nullptr;
  int64_t ld_residual = 0;
  ConvActivation act = ConvActivation::kNone;
  float clip_min = 0.f, clip_max = 0.f;
};

// a_next is prefetched along with this call's loads, one MR-float step per
// k: the A panel of the driver's next call, a slice of the next packed B
// block, or this call's own A when there is nothing worth fetching (never
// null; it may reach past the end of an operand, so it is only ever
// prefetched, never read). Spread over the call so that the fetch overlaps
// the FMAs instead of stalling on a burst of misses.
using SgemmUkernelFn = void (*)(int64_t kc, const float* a, const float* b, float* c, int64_t ldc, int m, int n,
                                bool accumulate, const SgemmTileEpilogue* ep, const float* a_next);

// Packs one full MR-row panel of row-major A (rows a + i·lda, k [0, kc)) as
// [k][MR]: the per-run packing of raw activations (a ViT's linear layers).
using SgemmPackAFn = void (*)(const float* a, int64_t lda, int64_t kc, float* d);

// The same micro-kernel reading A where it lies instead of from a packed
// panel: element (i, k) of the tile's A at a[k * lda + i] (a transposed A
// whose MR rows are contiguous for each k: an NCHW image's pixels, for the
// pixel-major 1x1 convolution). Only the tile's m live rows are read.
using SgemmUkernelStridedAFn = void (*)(int64_t kc, const float* a, int64_t lda, const float* b, float* c,
                                        int64_t ldc, int m, int n, bool accumulate, const SgemmTileEpilogue* ep,
                                        const float* a_next);

struct SgemmUkernel {
  SgemmUkernelFn fn = nullptr;
  int mr = 0, nr = 0;
  const char* name = "";  // gemm_f32_<MR>x<NR>__<isa>, as in profiles
  SgemmPackAFn pack_a = nullptr;  // optional; the driver's portable loop otherwise
  SgemmUkernelStridedAFn fn_strided_a = nullptr;  // optional: SgemmOperand::in_place needs it
};

// Straightforward triple loop (float accumulation in k order): the ground
// truth for tests and the kScalar path of callers that have no other kernel.
void sgemm_ref(int64_t m, int64_t n, int64_t k, const float* a, int64_t lda, const float* b, int64_t ldb, float* c,
               int64_t ldc, const SgemmEpilogue& ep);

// Portable micro-kernel (4 x 16), for CPUs without a SIMD set and as the
// model the SIMD kernels follow.
const SgemmUkernel& sgemm_ukernel_ref();

// Stores an MR x NR accumulator tile (row stride `tile_ld`) into the m x n
// corner of C, adding C when `accumulate` and applying `ep` when non-null.
// SIMD kernels call it for edge tiles; it is plain scalar code.
void sgemm_store_tile(const float* tile, int tile_ld, float* c, int64_t ldc, int m, int n, bool accumulate,
                      const SgemmTileEpilogue* ep);

// The activation on one value, exactly as conv_activation_f32 computes it.
inline float sgemm_activate(ConvActivation act, float clip_min, float clip_max, float v) {
  switch (act) {
    case ConvActivation::kNone: return v;
    case ConvActivation::kRelu: return v > 0.f ? v : 0.f;
    case ConvActivation::kClip: return v < clip_min ? clip_min : (v > clip_max ? clip_max : v);
    case ConvActivation::kHardSwish: {
      const float t = v + 3.f;
      return v * (t < 0.f ? 0.f : (t > 6.f ? 6.f : t)) / 6.f;
    }
  }
  return v;
}

}  // namespace synet
