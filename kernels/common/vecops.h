// Vectorised FP32 kernels for the memory-bound ops: LayerNorm, Softmax, GELU,
// unary activations, Clip, binary elementwise, pooling, Resize and the
// QuantizeLinear / DequantizeLinear edges of INT8 islands.
//
// Each kernel set (kernels/<isa>/vecops_<isa>.cpp) compiles
// vecops_impl.h / vecops_spatial_impl.h once with its own flags and exports a
// VecOps table of single-threaded range functions; vecops_run.h holds the
// threaded drivers the ops call. kScalar never comes here: ops keep the
// reference kernels in kernels/ref for it.
//
// Accuracy against the reference kernels (what tests/kernels/*_vec_test.cpp
// check):
//  - exact: binary Add/Sub/Mul/Div, Relu, Neg, Clip, HardSigmoid, HardSwish,
//    MaxPool, AveragePool (except windows >= 8 columns wide with < 16
//    outputs per row, summed along the window: ~1e-7 relative), Resize
//    (nearest and linear), QuantizeLinear, DequantizeLinear. These do the
//    reference's float operations in the reference's order, lane by lane.
//    The x86 files are built with -ffp-contract=off (CMakeLists.txt) because
//    the x86-64 reference has no FMA to contract into; on aarch64 both the
//    reference and the NEON file keep GCC's default contraction.
//  - reordered sums: LayerNorm (float instead of double statistics),
//    GlobalAveragePool, wide-window AveragePool, Softmax's denominator:
//    ~1e-6 relative.
//  - polynomial transcendentals (vec.h vexp, vec_math.h verf/vtanh): Softmax,
//    Sigmoid, Tanh, Erf, GELU, within a few 1e-7 absolute.
// Every output element is computed the same way whichever thread and chunk
// it falls in, so results are bit-identical for any thread count.
#pragma once

#include <cstddef>
#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/conv_ref.h"
#include "ref/elementwise_ref.h"
#include "ref/layernorm_ref.h"
#include "ref/pool_ref.h"
#include "ref/unary_ref.h"

namespace synet {

struct VecOps {
  const char* isa = "";  // "avx512", ... for kernel names ("softmax_f32__avx512")

  // Rows [r0, r1) of `norm` contiguous floats.
  void (*layernorm_rows)(const LayerNormParams& p, const float* x, const float* scale, const float* bias, float* y,
                         int64_t r0, int64_t r1) = nullptr;
  // Softmax over rows [r0, r1) of `dim` contiguous floats (the last axis).
  void (*softmax_rows)(const float* x, float* y, int64_t dim, int64_t r0, int64_t r1) = nullptr;
  // Elements [0, n) (callers offset the pointers).
  void (*gelu)(const float* x, float* y, int64_t n) = nullptr;
  // Only the ops unary_vectorised() accepts.
  void (*unary)(ref::UnaryOp op, const ref::UnaryParams& p, const float* x, float* y, int64_t n) = nullptr;
  void (*clip)(const float* x, float* y, int64_t n, float lo, float hi) = nullptr;
  // y[i] = a[i*sa] op b[i*sb]; (1,1), (1,0) and (0,1) are vectorised,
  // anything else runs lane by lane. Only the ops binary_vectorised() accepts.
  void (*binary)(ref::BinaryOp op, const float* a, int64_t sa, const float* b, int64_t sb, float* y,
                 int64_t n) = nullptr;
  // Sum of n floats (GlobalAveragePool), summed in a fixed order.
  float (*sum)(const float* x, int64_t n) = nullptr;
  // Pooling output rows [r0, r1), row r = plane * out_h + oh.
  void (*maxpool_rows)(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) = nullptr;
  void (*avgpool_rows)(const PoolParams& p, const float* x, float* y, int64_t r0, int64_t r1) = nullptr;
  // Resize building blocks over one output row of n columns:
  //   resize_hlerp: dst[j] = s[c0[j]] + (s[c1[j]] - s[c0[j]]) * lx[j]
  //   resize_vlerp: dst[j] = top[j] + (bot[j] - top[j]) * ly
  //   resize_gather: dst[j] = s[c0[j]]
  void (*resize_hlerp)(const float* s, const int32_t* c0, const int32_t* c1, const float* lx, float* dst,
                       int64_t n) = nullptr;
  void (*resize_vlerp)(const float* top, const float* bot, float ly, float* dst, int64_t n) = nullptr;
  void (*resize_gather)(const float* s, const int32_t* c0, float* dst, int64_t n) = nullptr;
  // QuantizeLinear / DequantizeLinear over [0, n), per tensor (ref/quantize_ref.h).
  void (*quantize_u8)(const float* x, uint8_t* q, int64_t n, float scale, int32_t zero_point) = nullptr;
  void (*quantize_s8)(const float* x, int8_t* q, int64_t n, float scale, int32_t zero_point) = nullptr;
  void (*dequantize_u8)(const uint8_t* q, float* x, int64_t n, float scale, int32_t zero_point) = nullptr;
  void (*dequantize_s8)(const int8_t* q, float* x, int64_t n, float scale, int32_t zero_point) = nullptr;
  // dst[t] = src[2 * t] for t < n: the stride-2 rows of im2col (strided
  // convolutions' packing, conv_im2col.h). Reads no further than src[2n-2].
  void (*copy_even)(const float* src, float* dst, int64_t n) = nullptr;
  // dst[c * ld_dst + r] = act(src[r * ld_src + c] + residual[c * ld_dst + r])
  // for channels [c0, c1) and rows [0, rows); residual may be null. The
  // output pass of the pixel-major convolution (conv_pixel_major_kernel.cpp).
  void (*transpose_act)(const float* src, int64_t ld_src, int64_t rows, const float* residual, float* dst,
                        int64_t ld_dst, ConvActivation act, float lo, float hi, int64_t c0, int64_t c1) = nullptr;
};

// The table for `isa`: nullptr for kScalar (the reference kernels), the
// portable 1-lane build for a set this binary does not carry.
const VecOps* vec_ops(IsaLevel isa);
const VecOps& vec_ops_portable();
#if defined(SYNET_HAVE_X86_KERNELS)
const VecOps& vec_ops_avx2();    // kernels/avx2/vecops_avx2.cpp
const VecOps& vec_ops_avx512();  // kernels/avx512/vecops_avx512.cpp
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const VecOps& vec_ops_neon();  // kernels/neon/vecops_neon.cpp
#endif

// Which ops the tables vectorise; the others stay on the reference kernels.
// Exp and Sqrt stay there because vexp clamps (no inf / 0 at the ends) and
// the reference Sqrt is already one instruction per element.
inline bool unary_vectorised(ref::UnaryOp op) {
  return op != ref::UnaryOp::kExp && op != ref::UnaryOp::kSqrt;
}
inline bool binary_vectorised(ref::BinaryOp op) {
  return op == ref::BinaryOp::kAdd || op == ref::BinaryOp::kSub || op == ref::BinaryOp::kMul ||
         op == ref::BinaryOp::kDiv;
}

}  // namespace synet
