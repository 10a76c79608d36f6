// Which convolution kernel runs a given geometry. The rules are about work,
// not about any one model:
//  - depthwise layers have no reduction worth a GEMM;
//  - small maps (a few vector widths of pixels: ResNet's 7x7 and 14x14
//    stages, PSP's pooled branches) put the output channels along the
//    lanes and broadcast the pixels (pixel-major GEMM), which wastes less on
//    edge padding and reuses each weight panel across all pixels;
//  - 1x1 stride-1 layers are a plain GEMM on the input;
//  - 3x3 stride-1 layers use Winograd F(4x4,3x3) when, after padding the
//    tile count to whole GEMM panels and the image to whole 4x4 tiles, it
//    still does well under 0.6x the direct multiplies (the transforms cost
//    the rest) and the channel counts make the 36 GEMMs worth running;
//  - on those small maps, 3x3 stride-1 layers with enough 2x2 tiles use
//    Winograd F(2x2,3x3) with the same transposition (tiles broadcast,
//    channels along the lanes): ResNet's 14x14 stage is 49 tiles, 7 panels
//    of 8, where the usual F(4x4) orientation would pad 16 tiles to 32 or
//    48 lanes; 7x7 maps stay direct (16 tiles cannot pay for the weights'
//    bytes);
//  - a stem (at most 4 input channels and 256 taps in all, output channels
//    a whole number of the set's channel block) runs direct from the
//    input's stride phases (conv_stem_kernel.cpp): the implicit GEMM spent
//    a quarter of its time gathering the stride-2 im2col of a 7x7 stem;
//  - everything else (strided, small 3x3 maps) is implicit GEMM.
#include <algorithm>

#include "common/sgemm.h"
#include "common/winograd_f23.h"
#include "ops/compute/conv_fast.h"

namespace synet::compute {

namespace {

constexpr double kWinogradMaxWorkRatio = 0.6;
constexpr int64_t kWinogradMinChannels = 16;

bool winograd_pays(const ConvParams& p, IsaLevel isa) {
  if (p.kernel_h != 3 || p.kernel_w != 3 || p.stride_h != 1 || p.stride_w != 1 || p.group != 1) return false;
  if (p.in_c < kWinogradMinChannels || p.out_c < kWinogradMinChannels) return false;
  const int64_t tiles = winograd_tile_count(p);
  const int64_t nr = sgemm_plan(isa, nullptr, p.out_c, tiles, p.in_c, 1).uk.nr;
  const double wino = static_cast<double>((tiles + nr - 1) / nr * nr) * 36.0;
  const double direct = static_cast<double>(p.out_h * p.out_w) * 9.0;
  return wino < kWinogradMaxWorkRatio * direct;
}

// Fewer than this many NR-pixel panels per image: the output channels go
// along the vector lanes instead (see conv_pixel_major_kernel.cpp).
constexpr int64_t kPixelMajorMaxPixelPanels = 5;
constexpr int64_t kPixelMajorMinChannels = 16;

bool pixel_major_pays(const ConvParams& p, IsaLevel isa) {
  if (p.group != 1 || p.out_c < kPixelMajorMinChannels) return false;
  return p.out_h * p.out_w < kPixelMajorMaxPixelPanels * sgemm_ukernel(isa).nr;
}

// The pixel-major Winograd F(2x2,3x3) streams its transformed weights, 16/9
// of the direct ones, from memory once per run and uses each for only
// `tiles` GEMM rows; direct convolution uses each weight for every pixel.
// Both costs are counted in multiplies per (input, output) channel pair,
// whichever is larger of the multiplies and the weight bytes times this
// rate: the FMA rate over the DRAM bandwidth (this machine: ~200 GMAC/s on
// two threads against ~25 GB/s; embedded boards are in the same range).
// Measured in resnet50: F(4x4) transposed (36 x 16 tiles, 4x the bytes) was
// 2x faster alone but barely faster in the model.
constexpr double kMacsPerWeightByte = 8.0;

bool winograd_pixel_major_pays(const ConvParams& p, IsaLevel isa) {
  if (p.kernel_h != 3 || p.kernel_w != 3 || p.stride_h != 1 || p.stride_w != 1 || p.group != 1) return false;
  if (p.in_c < kWinogradMinChannels || p.out_c < kWinogradMinChannels || !pixel_major_pays(p, isa)) return false;
  const int64_t tiles = winograd_f23_tiles(p, nullptr, 0);
  const int64_t mr = sgemm_plan(isa, nullptr, tiles, p.out_c, p.in_c, 1).uk.mr;
  const double bytes = static_cast<double>(sizeof(float)) * kMacsPerWeightByte;
  const double wino = std::max(static_cast<double>((tiles + mr - 1) / mr * mr), bytes) * kWino23Points;
  const double direct = std::max(static_cast<double>(p.out_h * p.out_w), bytes) * 9.0;
  return wino < kWinogradMaxWorkRatio * direct;
}

}  // namespace

ConvAlgorithm choose_conv_algorithm(const ConvParams& p, IsaLevel isa) {
  if (isa == IsaLevel::kScalar) return ConvAlgorithm::kReference;
  if (p.group > 1 && p.group == p.in_c && p.group == p.out_c) return ConvAlgorithm::kDepthwise;
  if (conv_stem_applies(p, isa)) return ConvAlgorithm::kStem;
  if (winograd_pixel_major_pays(p, isa)) return ConvAlgorithm::kWinogradPixelMajor;
  if (pixel_major_pays(p, isa)) return ConvAlgorithm::kPixelMajorGemm;
  if (conv_is_pointwise(p)) return ConvAlgorithm::kPointwiseGemm;
  if (winograd_pays(p, isa)) return ConvAlgorithm::kWinograd;
  // Tiny groups (a few output channels each) would waste most of every
  // GEMM tile; the direct reference loop is as good there.
  if (p.out_c / p.group < 4) return ConvAlgorithm::kReference;
  return ConvAlgorithm::kImplicitGemm;
}

const char* conv_algorithm_name(ConvAlgorithm a) {
  switch (a) {
    case ConvAlgorithm::kReference: return "reference";
    case ConvAlgorithm::kPointwiseGemm: return "pointwise-gemm";
    case ConvAlgorithm::kImplicitGemm: return "implicit-gemm";
    case ConvAlgorithm::kPixelMajorGemm: return "pixel-major-gemm";
    case ConvAlgorithm::kWinograd: return "winograd-f43";
    case ConvAlgorithm::kWinogradPixelMajor: return "winograd-f23-pixel-major";
    case ConvAlgorithm::kDepthwise: return "depthwise";
    case ConvAlgorithm::kStem: return "stem-direct";
  }
  return "?";
}

}  // namespace synet::compute
