// Implicit-GEMM convolution: B = im2col(X) is never formed; the SGEMM driver
// asks for one [kc][NR] panel at a time and this packer gathers it straight
// from the NCHW image (zero for padding). Row p of B is (c, kh, kw) in W's
// OIHW order, column n is output pixel (n / out_w, n % out_w), so
// Y[oc, n] = W[oc, :] · B[:, n] is the convolution of one image and group.
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"

namespace synet {

// dst[t] = src[2 * t], t < n: VecOps::copy_even.
using Im2colCopyEvenFn = void (*)(const float* src, float* dst, int64_t n);

struct Im2colSource {
  const ConvParams* p = nullptr;
  const float* x = nullptr;  // first input channel of this image and group: [in_c/group, in_h, in_w]
  // The kernel set's VecOps::copy_even for stride-2 rows; null: the portable table's.
  Im2colCopyEvenFn copy_even = nullptr;
};

// SgemmPackBFn over an Im2colSource.
void im2col_pack_panel(const void* source, int64_t col0, int64_t k0, int64_t kc, int nr, float* dst);

// The transposed form, for the pixel-major convolution (A = im2col(X)ᵀ):
// rows [k0, k1) of every MR-pixel panel of the packed SGEMM A operand
// ([ceil(P/MR)][K][MR], P = out_h*out_w, K = in_c/group*kernel_h*kernel_w),
// zero past the last pixel. Disjoint k ranges may be packed by different
// threads.
void im2col_pack_a(const Im2colSource& source, int mr, int64_t k0, int64_t k1, float* dst);

}  // namespace synet
