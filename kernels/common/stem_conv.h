// Direct convolution for the first layer of an image model (a "stem": a few
// input channels, a 3x3 to 7x7 window, often stride 2), with no im2col and no
// per-run packing. The input is split once per run into its stride phases
// (column j of phase f is padded column j * stride_w + f), so every tap of a
// row of output pixels is one contiguous run of a phase row; a register tile
// of R output channels x NV vectors of output pixels then takes, per tap, NV
// loads and R weight broadcasts for R * NV FMAs, and stores straight into
// the NCHW output. With K = in_c * kh * kw small (resnet50's 7x7 stem: 147),
// the packed weights (37 KB for 64 channels) stay in L1 for the whole image.
//
// The implicit GEMM this replaces gathered a stride-2 im2col panel for
// every 48 output pixels: copy_even and the panel packing took a quarter of
// its time on the LORT stem (20 % of the samples, the micro-kernel 55 %).
#pragma once

#include <cstdint>

#include "platform/cpu_features.h"
#include "ref/conv_ref.h"

namespace synet {

// One output row oy of one image. xs: the phase planes; the run of tap k
// (k = (c, kh, kw) in that order) for output pixels [ox, ox + n) starts at
// xs[oy * stride_h * pws + off[k] + ox]. w: [out_c / R][K][R] (R = the
// set's channel_block); bias [out_c] or null; residual and y: one image
// [out_c][out_plane], row oy at + oy * out_w. Columns of xs up to
// round_up(out_w, vector width) + the widest tap may be read.
struct StemConvRow {
  const float* xs = nullptr;
  const float* w = nullptr;
  const int32_t* off = nullptr;
  const float* bias = nullptr;
  const float* residual = nullptr;
  float* y = nullptr;
  int64_t k = 0, out_c = 0, out_w = 0, out_plane = 0;
  int64_t stride_h = 1, pws = 0;
  ConvActivation act = ConvActivation::kNone;
  float clip_min = 0.f, clip_max = 0.f;
};
using StemConvRowFn = void (*)(const StemConvRow& a, int64_t oy);

struct StemConvKernelSet {
  StemConvRowFn row = nullptr;
  int channel_block = 1;  // R: out_c must be a multiple of it
  int lanes = 1;          // pixels per vector
  const char* name = "";
};

const StemConvKernelSet& stem_conv_kernels(IsaLevel isa);
const StemConvKernelSet& stem_conv_kernels_portable();
#if defined(SYNET_HAVE_X86_KERNELS)
const StemConvKernelSet& stem_conv_kernels_avx2();
const StemConvKernelSet& stem_conv_kernels_avx512();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
const StemConvKernelSet& stem_conv_kernels_neon();
#endif

}  // namespace synet
