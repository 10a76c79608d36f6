// Optimized FP32 convolution kernels; conv_op.cpp's create() picks one (see
// choose_conv_algorithm) and keeps the reference kernel for kScalar.
#pragma once

#include <memory>
#include <vector>

#include "ops/op_def.h"
#include "ref/conv_ref.h"

namespace synet::compute {

enum class ConvAlgorithm {
  kReference,
  kPointwiseGemm,
  kImplicitGemm,
  kPixelMajorGemm,
  kWinograd,
  kWinogradPixelMajor,
  kDepthwise,
  kStem
};

// The algorithm for this geometry on `isa` (kScalar always gets kReference).
ConvAlgorithm choose_conv_algorithm(const ConvParams& p, IsaLevel isa);
const char* conv_algorithm_name(ConvAlgorithm a);

// The direct stem kernel (conv_stem_kernel.cpp) takes a convolution of at
// most this many input channels and taps (c * kh * kw: its packed weights
// stay in L1) whose output channels are whole vectors.
constexpr int64_t kStemMaxInputChannels = 4;
constexpr int64_t kStemMaxTaps = 256;
bool conv_stem_applies(const ConvParams& p, IsaLevel isa);

// A row stride for scratch matrices whose rows are read or written a few at
// a time across many rows: `floats` rounded up to whole cache lines, and to
// an odd number of them. At a whole multiple of 4 KB, rows fall into one L1
// set of 12 ways. Winograd's V and M hold 36 (F(2x2): 16) frequencies of
// in_c x nb floats -- 3072 for 64 channels and 48 tiles, a multiple of 1024
// for any channel count that is a multiple of 64 -- and the transforms store
// (load) all 36 of a vector of tiles one after another: resnet50's
// 64-channel 3x3 at 56x56 alone went 0.56 -> 0.39 ms on 2 threads (0.83 ->
// 0.71 on one), lort's PSP bottleneck 54 -> 48 ms. The pixel-major kernel's
// Y^T ([pixels][out_c], 4 or 8 KB rows at 1024 or 2048 channels) likewise.
inline int64_t odd_cache_line_stride(int64_t floats) {
  const int64_t lines = (floats + 15) / 16;
  return (lines % 2 == 0 ? lines + 1 : lines) * 16;
}

// 4x4 output tiles of a Winograd F(4x4,3x3) plan over all dilation phases.
int64_t winograd_tile_count(const ConvParams& p);

// Every (oc, ic) 3x3 filter of the OIHW weight w through a Winograd filter
// transform of `points` values, as `points` planes of [out_c][in_c] (group 1).
std::vector<float> winograd_filter_planes(const ConvParams& p, const float* w, int points,
                                          void (*filter)(const float* g, float* u));

// w is the constant OIHW weight. Each packs / transforms it once here.
std::unique_ptr<Kernel> make_conv_pointwise_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_implicit_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_pixel_major_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_winograd(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_winograd_pixel_major(const ConvParams& p, const float* w,
                                                       const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_stem(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_depthwise(const ConvParams& p, const float* w, const KernelConfig& config);

}  // namespace synet::compute
