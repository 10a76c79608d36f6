// The output pass of the pixel-major convolution (VecOps::transpose_act):
// the GEMM leaves Yᵀ as [pixels][channels]; this writes Y as NCHW planes,
// adding the residual and applying the fused activation, in kLanes x kLanes
// blocks transposed in registers (vec_transpose.h). Compiled per kernel set
// like vecops_impl.h. The float operations are the GEMM epilogue's, in its
// order ((acc + bias) + residual, then the activation), so the result equals
// what the usual orientation's tile store computes from the same sum.
#pragma once

#include <cstdint>

#include "common/vec.h"
#include "common/vec_activation.h"
#include "common/vec_transpose.h"
#include "ref/conv_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

// dst[c * ld_dst + r] = act(src[r * ld_src + c] + residual[c * ld_dst + r])
// for channels c in [c0, c1) and rows r in [0, rows); residual may be null.
void transpose_act_impl(const float* src, int64_t ld_src, int64_t rows, const float* residual, float* dst,
                        int64_t ld_dst, ConvActivation act, float lo, float hi, int64_t c0, int64_t c1) {
  constexpr int L = VecF::kLanes;
  VecF blk[L];
  for (int64_t c = c0; c < c1; c += L) {
    const int nc = static_cast<int>(c1 - c < L ? c1 - c : L);
    for (int64_t r = 0; r < rows; r += L) {
      const int nr = static_cast<int>(rows - r < L ? rows - r : L);
      for (int i = 0; i < L; ++i) {
        const float* s = src + (r + i) * ld_src + c;
        blk[i] = i >= nr ? VecF::zero() : (nc == L ? VecF::load(s) : VecF::load_n(s, nc));
      }
      transpose_lanes(blk);
      for (int j = 0; j < nc; ++j) {
        const int64_t off = (c + j) * ld_dst + r;
        VecF v = blk[j];
        if (residual != nullptr) v = v + (nr == L ? VecF::load(residual + off) : VecF::load_n(residual + off, nr));
        v = conv_activate(v, act, lo, hi);
        if (nr == L) {
          v.store(dst + off);
        } else {
          v.store_n(dst + off, nr);
        }
      }
    }
  }
}

}  // namespace
}  // namespace synet
