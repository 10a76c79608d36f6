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
