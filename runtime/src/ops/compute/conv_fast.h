// Optimized FP32 convolution kernels; conv_op.cpp's create() picks one (see
// choose_conv_algorithm) and keeps the reference kernel for kScalar.
#pragma once

#include <memory>

#include "ops/op_def.h"
#include "ref/conv_ref.h"

namespace synet::compute {

// A Conv node's run-time operands: X, W, the optional bias and the fused
// residual (inputs 2 and 3, see conv_op.cpp), and Y.
struct ConvOperands {
  const float* x;
  const float* w;
  const float* bias;
  const float* residual;
  float* y;
};
inline ConvOperands conv_operands(const KernelArgs& a) {
  return {a.inputs[0].as<const float>(), a.inputs[1].as<const float>(),
          a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr,
          a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr, a.outputs[0].as<float>()};
}

enum class ConvAlgorithm { kReference, kPointwiseGemm, kImplicitGemm, kPixelMajorGemm, kWinograd, kDepthwise };

// The algorithm for this geometry on `isa` (kScalar always gets kReference).
ConvAlgorithm choose_conv_algorithm(const ConvParams& p, IsaLevel isa);
const char* conv_algorithm_name(ConvAlgorithm a);

// 4x4 output tiles of a Winograd F(4x4,3x3) plan over all dilation phases.
int64_t winograd_tile_count(const ConvParams& p);

// w is the constant OIHW weight. Each packs / transforms it once here.
std::unique_ptr<Kernel> make_conv_pointwise_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_implicit_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_pixel_major_gemm(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_winograd(const ConvParams& p, const float* w, const KernelConfig& config);
std::unique_ptr<Kernel> make_conv_depthwise(const ConvParams& p, const float* w, const KernelConfig& config);

}  // namespace synet::compute
