// Conv(Resize(P), W) + R without forming the resized map (contract:
// ref/resize_conv_ref.h). Both operators are linear, and the resize acts on
// each channel alone, so the channel mixing can run first on the small map:
//   Q_t = W_t · P            for each of the kh x kw taps t   (one GEMM)
//   Y[o, y, x] = R + sum_t Resize(Q_t)[o, y·s - pad + t_y·d, x·s - pad + t_x·d]
// and the resize of Q_t is only ever sampled, two source rows by two source
// columns, at the positions the convolution reads (zero outside the resized
// map, which is the convolution's zero padding). For a PSP head's 6x6 pooled
// branch under a 3x3 convolution to 30x40 that is 85 M multiplies in the GEMM
// and ~6 M in the sampling, against 2.8 G for the convolution of the
// upsampled map.
//
// Run: (1) Q = Pᵀ · [W_t]ᵀ, pixel-major [h·w][taps·O] (packed GEMM, W packed
// at load); then per output row, on one thread: (2) the row samples of each
// tap row, summed on the small map, [t_x][w][O] (L1-sized); (3) from those,
// the column samples of each tap column, [x][O]; (4) transposed into NCHW
// with R added. Rows before columns keeps (3), the larger pass, in L1 (the
// other order streamed a [h][t_y][x][O] intermediate through L2; the time did
// not move measurably, the scratch shrank). What the four lort_r50_psp
// branches do cost (~4 ms on two threads) is mostly the GEMM reading its
// 9.4 MB of float weights per branch from DRAM for a 1..36-pixel map, and the
// transposes.
// Every output element is computed the same way whatever the thread count.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "common/qlinear.h"
#include "common/sgemm.h"
#include "platform/cpu_features.h"
#include "ref/resize_conv_ref.h"

namespace synet {

struct VecOps;

class ResizeConv {
 public:
  // Kernel extents the factorised kernel takes (the op falls back to the
  // reference beyond): bounds the samples summed per output element.
  static constexpr int kMaxKernel = 16;
  static constexpr int kMaxTerms = 2 * kMaxKernel;
  // w: [O, C, kh, kw]; p.rows / p.cols are read here and not kept.
  ResizeConv(const ResizeConvParams& p, const float* w, IsaLevel isa, const CpuFeatures* cpu, int threads);
  size_t scratch_bytes() const;
  // The INT8 form (`synet calibrate`): x uint8 with zero point x_zp, w int8
  // [O, C, kh, kw], scale[o] = w_scale[o] · x_scale. Q comes from the INT8
  // linear GEMM (common/qlinear.h, exact in int32, then scaled to float);
  // the sampling is the float form's. A quarter of the weight bytes, which
  // is what the GEMM on a 1..36-pixel map waits on.
  ResizeConv(const ResizeConvParams& p, const int8_t* w, const float* scale, int32_t x_zp, IsaLevel isa,
             const CpuFeatures* cpu, int threads);
  // x [batch, C, in_h, in_w]; residual null or Y's shape; scratch 64-byte aligned.
  void run(const float* x, const float* residual, float* y, void* scratch, ThreadPool* pool) const;
  void run_u8(const uint8_t* x, const float* residual, float* y, void* scratch, ThreadPool* pool) const;
  const char* name() const { return name_; }

 private:
  // One source sample along an axis: index into the small map and weight.
  struct Term {
    int32_t src;
    float w;
  };
  // terms for output position o and tap k: [begin[o*taps+k], begin[o*taps+k+1]).
  struct AxisTerms {
    std::vector<int32_t> begin;
    std::vector<Term> terms;
  };
  void init_sampling(const ResizeConvParams& p, IsaLevel isa);
  // Steps (2)-(4) for one batch item from Q; slots: the per-thread scratch.
  void sample(const float* q, const float* residual, float* y, float* slots, ThreadPool* pool) const;
  static AxisTerms make_terms(const ResizeAxisTable& t, int64_t out, int64_t taps, int64_t stride, int64_t dilation,
                              int64_t pad, int64_t resized);

  ResizeConvParams p_;
  SgemmPlan plan_;
  AlignedFloats packed_w_;  // B = [C][taps·O], packed
  QgemmPlan qplan_;
  QlinearWeights qweights_;     // rows t·O + o, packed
  std::vector<float> q_scale_;  // per row
  size_t xt_bytes_ = 0;
  AxisTerms rows_, cols_;
  const VecOps* vec_ = nullptr;
  int threads_ = 1;
  const char* name_ = "resize_conv_f32";
  size_t q_floats_ = 0, g_floats_ = 0, z_floats_ = 0, gemm_bytes_ = 0;  // g, z: per thread
};

}  // namespace synet
