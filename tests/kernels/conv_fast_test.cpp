// Optimized FP32 convolutions (pointwise GEMM, implicit GEMM, pixel-major GEMM, Winograd
// F(4x4,3x3) incl. dilation, depthwise) against the scalar reference conv,
// for every SIMD kernel set this CPU runs: random geometries with odd sizes,
// asymmetric padding, strides, dilations, groups, every fused epilogue, two
// images; 1 vs 2 threads bit-identical (Winograd by tiles also 3 and 5); and which algorithm each
// geometry gets.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "common/sgemm.h"
#include "common/stem_conv.h"
#include "kernel_test_util.h"
#include "ops/compute/conv_fast.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)
using compute::ConvAlgorithm;

struct Geo {
  int64_t n, c, h, w, oc, k, stride, dil, pad_t, pad_l, pad_b, pad_r, group;
  const char* act;  // "", "relu", "clip", "hardswish"
  bool bias, residual;
};

int64_t out_dim(int64_t in, int64_t k, int64_t s, int64_t d, int64_t p0, int64_t p1) {
  return (in + p0 + p1 - d * (k - 1) - 1) / s + 1;
}

void build(OpHarness& h, const Geo& g, std::mt19937& rng) {
  h.node.op = OpType::kConv;
  h.node.set_attr_ints("pads", {g.pad_t, g.pad_l, g.pad_b, g.pad_r});
  h.node.set_attr_ints("strides", {g.stride, g.stride});
  h.node.set_attr_ints("dilations", {g.dil, g.dil});
  h.node.set_attr_int("group", g.group);
  if (std::string(g.act).size()) h.node.set_attr_string("activation", g.act);
  if (std::string(g.act) == "clip") {
    h.node.set_attr_float("clip_min", -0.3f);
    h.node.set_attr_float("clip_max", 0.6f);
  }
  const int64_t oh = out_dim(g.h, g.k, g.stride, g.dil, g.pad_t, g.pad_b);
  const int64_t ow = out_dim(g.w, g.k, g.stride, g.dil, g.pad_l, g.pad_r);
  h.add(Shape{g.n, g.c, g.h, g.w}, randv(static_cast<size_t>(g.n * g.c * g.h * g.w), rng), false);
  h.add(Shape{g.oc, g.c / g.group, g.k, g.k}, randv(static_cast<size_t>(g.oc * g.c / g.group * g.k * g.k), rng), true);
  if (g.bias || g.residual) h.add(Shape{g.oc}, randv(static_cast<size_t>(g.oc), rng), true);
  if (g.residual) h.add(Shape{g.n, g.oc, oh, ow}, randv(static_cast<size_t>(g.n * g.oc * oh * ow), rng), false);
}

std::string describe(const Geo& g) {
  return "n" + std::to_string(g.n) + " c" + std::to_string(g.c) + " " + std::to_string(g.h) + "x" +
         std::to_string(g.w) + " oc" + std::to_string(g.oc) + " k" + std::to_string(g.k) + " s" +
         std::to_string(g.stride) + " d" + std::to_string(g.dil) + " pad" + std::to_string(g.pad_t) +
         std::to_string(g.pad_l) + std::to_string(g.pad_b) + std::to_string(g.pad_r) + " g" + std::to_string(g.group) +
         " act'" + g.act + "'" + (g.residual ? " +res" : "");
}

class ConvFastTest : public ::testing::TestWithParam<IsaLevel> {
 protected:
  // Runs g on the reference and on GetParam() (1 and 2 threads); checks the
  // kernel name prefix, bit-identity across thread counts and the error.
  void check(const Geo& g, const char* expect_prefix, std::mt19937& rng) {
    OpHarness h;
    build(h, g, rng);
    std::string ref_name, one_name, two_name;
    const auto want = h.run(IsaLevel::kScalar, 1, &ref_name);
    const auto one = h.run(GetParam(), 1, &one_name);
    const auto two = h.run(GetParam(), 2, &two_name);
    const std::string what = describe(g) + " kernel " + one_name;
    ASSERT_EQ(ref_name, "conv_f32_ref");
    EXPECT_EQ(one_name.rfind(expect_prefix, 0), 0u) << what;
    ASSERT_EQ(one.size(), want.size());
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "threads changed bits: " << what;
    // Inputs and weights are uniform in [-1, 1]: an output is a sum of
    // K = c/group*k*k products, of typical size sqrt(K)/3. Direct and GEMM
    // orderings differ by float rounding, measured at <= 6e-7 sqrt(K);
    // Winograd's transforms scale values by up to ~10 before the sum
    // (measured <= 1e-5 sqrt(K)). Bounds are ~4x the measured worst case.
    const double k_terms = static_cast<double>(g.c / g.group * g.k * g.k);
    const bool wino = std::string(expect_prefix).rfind("winograd", 0) == 0;
    const double tol = (wino ? 4e-5 : 3e-6) * std::sqrt(k_terms);
    double max_err = 0;
    size_t worst = 0;
    for (size_t i = 0; i < want.size(); ++i) {
      const double e = std::fabs(double(one[i]) - want[i]);
      if (!(e <= max_err)) {
        max_err = e;
        worst = i;
      }
    }
    EXPECT_LE(max_err, tol) << what << ": element " << worst << " got " << one[worst] << " want " << want[worst];
    EXPECT_GE(cosine(one, want), 0.99999) << what;
  }

  void SetUp() override {
    if (!cpu_runs(GetParam())) GTEST_SKIP() << "this CPU lacks " << isa_label(GetParam());
  }

  // The kernel GetParam() runs g with (the weights do not matter).
  std::string kernel_name(const Geo& g) {
    std::mt19937 rng(1);
    OpHarness h;
    build(h, g, rng);
    std::string name;
    h.run(GetParam(), 1, &name);
    return name;
  }
};

const char* const kActs[] = {"", "relu", "clip", "hardswish"};

TEST_P(ConvFastTest, AlgorithmChoice) {
  const IsaLevel isa = GetParam();
  auto algo = [&](int64_t c, int64_t hw, int64_t oc, int64_t k, int64_t s, int64_t d, int64_t group) {
    ConvParams p;
    p.in_c = c;
    p.in_h = p.in_w = hw;
    p.out_c = oc;
    p.kernel_h = p.kernel_w = k;
    p.stride_h = p.stride_w = s;
    p.dilation_h = p.dilation_w = d;
    p.pad_top = p.pad_left = d * (k - 1) / 2;
    p.out_h = p.out_w = (hw + 2 * p.pad_top - d * (k - 1) - 1) / s + 1;
    p.group = group;
    return compute::choose_conv_algorithm(p, isa);
  };
  EXPECT_EQ(algo(64, 56, 64, 3, 1, 1, 1), ConvAlgorithm::kWinograd);
  EXPECT_EQ(algo(256, 32, 256, 3, 1, 2, 1), ConvAlgorithm::kWinograd);  // dilated trunk
  EXPECT_EQ(algo(512, 32, 512, 3, 1, 4, 1), ConvAlgorithm::kWinograd);
  // Small maps: output channels along the lanes.
  EXPECT_EQ(algo(512, 7, 512, 3, 1, 1, 1), ConvAlgorithm::kPixelMajorGemm);  // 16 2x2 tiles: weights' bytes decide
  // resnet50's 14x14 3x3: a small map only for 48-wide panels (AVX-512),
  // and there Winograd F(2x2) with 49 tiles as rows; elsewhere F(4x4) with
  // 16 tiles along the (narrower) lanes.
  EXPECT_EQ(algo(256, 14, 256, 3, 1, 1, 1), sgemm_ukernel(isa).nr == 48 ? ConvAlgorithm::kWinogradPixelMajor
                                                                         : ConvAlgorithm::kWinograd);
  EXPECT_NE(algo(12, 14, 256, 3, 1, 1, 1), ConvAlgorithm::kWinogradPixelMajor);  // too few input channels
  EXPECT_EQ(algo(2048, 7, 512, 1, 1, 1, 1), ConvAlgorithm::kPixelMajorGemm);
  EXPECT_EQ(algo(1024, 14, 2048, 1, 2, 1, 1), ConvAlgorithm::kPixelMajorGemm);  // downsample to 7x7
  EXPECT_EQ(algo(2048, 2, 512, 1, 1, 1, 1), ConvAlgorithm::kPixelMajorGemm);    // PSP pooled branch
  EXPECT_EQ(algo(64, 7, 8, 1, 1, 1, 1), ConvAlgorithm::kPointwiseGemm);         // too few channels for it
  EXPECT_EQ(algo(64, 7, 64, 3, 1, 1, 2), ConvAlgorithm::kImplicitGemm);         // grouped
  EXPECT_EQ(algo(64, 56, 128, 3, 2, 1, 1), ConvAlgorithm::kImplicitGemm);
  EXPECT_EQ(algo(3, 224, 64, 7, 2, 1, 1), ConvAlgorithm::kStem);          // resnet50's stem
  EXPECT_EQ(algo(3, 224, 16, 3, 2, 1, 1), ConvAlgorithm::kStem);          // lraspp's
  EXPECT_EQ(algo(5, 56, 64, 3, 2, 1, 1), ConvAlgorithm::kImplicitGemm);   // too many input channels
  EXPECT_NE(algo(3, 224, 768, 16, 16, 1, 1), ConvAlgorithm::kStem);  // ViT patches: 768 taps
  if (20 % stem_conv_kernels(isa).channel_block != 0) {
    EXPECT_NE(algo(3, 56, 20, 3, 1, 1, 1), ConvAlgorithm::kStem);  // channels not whole vectors
  }
  EXPECT_EQ(algo(256, 30, 64, 1, 1, 1, 1), ConvAlgorithm::kPointwiseGemm);
  EXPECT_EQ(algo(96, 30, 96, 3, 2, 1, 96), ConvAlgorithm::kDepthwise);
  EXPECT_EQ(algo(8, 30, 8, 3, 1, 1, 4), ConvAlgorithm::kReference);  // 2 output channels per group
  EXPECT_EQ(compute::choose_conv_algorithm(ConvParams{}, IsaLevel::kScalar), ConvAlgorithm::kReference);
}

TEST_P(ConvFastTest, Pointwise) {
  std::mt19937 rng(21);
  int i = 0;
  for (int64_t c : {1, 5, 37, 130})
    for (int64_t oc : {3, 17, 64}) {
      // >= 240 pixels: smaller maps take the pixel-major kernel (below).
      const Geo g{2, c, 16 + i % 3, 17 + i % 5, oc, 1, 1, 1, 0, 0, 0, 0, 1, kActs[i % 4], i % 2 == 0, i % 3 == 0};
      check(g, "conv_f32_1x1__", rng);
      ++i;
    }
}

TEST_P(ConvFastTest, ImplicitGemmStridedStemsGroupsPadding) {
  std::mt19937 rng(22);
  const Geo cases[] = {
      {2, 3, 31, 29, 18, 7, 2, 1, 3, 3, 3, 3, 1, "relu", true, false},     // stem, channels off the vector width
      {1, 16, 33, 31, 24, 3, 2, 1, 1, 1, 1, 1, 1, "", true, true},          // strided 3x3
      {1, 8, 9, 9, 12, 3, 1, 1, 0, 2, 1, 0, 1, "clip", false, false},       // asymmetric pad
      {2, 12, 17, 15, 20, 3, 1, 2, 2, 2, 2, 2, 1, "hardswish", true, true}, // dilated, 12 channels: no Winograd
      {1, 16, 12, 10, 32, 3, 1, 1, 1, 1, 1, 1, 4, "", true, false},         // grouped
      {1, 24, 32, 32, 16, 1, 2, 1, 0, 0, 0, 0, 1, "", true, true},          // 1x1 stride 2
      {1, 6, 20, 18, 8, 5, 3, 1, 2, 1, 0, 2, 1, "relu", false, false},      // 5x5 stride 3
      {1, 5, 8, 8, 7, 3, 1, 1, 4, 4, 4, 4, 1, "", true, false},             // padding wider than kernel
  };
  for (const Geo& g : cases) check(g, "conv_f32_igemm__", rng);
}

// Maps of a few vector widths of pixels or less (ResNet's 7x7 / 14x14
// stages, PSP's pooled 1x1 / 2x2 / 3x3 / 6x6 branches): 1x1, 3x3, strided,
// dilated and padded, channel counts off the tile sizes, every epilogue.
TEST_P(ConvFastTest, PixelMajorSmallMaps) {
  std::mt19937 rng(26);
  const Geo cases[] = {
      {1, 64, 7, 7, 100, 1, 1, 1, 0, 0, 0, 0, 1, "hardswish", true, true},  // 1x1, 7x7
      {2, 48, 1, 1, 40, 1, 1, 1, 0, 0, 0, 0, 1, "relu", true, false},       // pooled 1x1
      {1, 48, 2, 2, 17, 1, 1, 1, 0, 0, 0, 0, 1, "", false, false},          // pooled 2x2
      {1, 33, 3, 3, 64, 1, 1, 1, 0, 0, 0, 0, 1, "clip", true, true},        // pooled 3x3
      {1, 40, 6, 6, 50, 1, 1, 1, 0, 0, 0, 0, 1, "relu", true, true},        // pooled 6x6
      {1, 32, 7, 7, 40, 3, 1, 1, 1, 1, 1, 1, 1, "relu", true, false},       // 3x3, 7x7
      {2, 19, 7, 8, 37, 3, 1, 1, 1, 1, 1, 1, 1, "hardswish", true, true},   // 3x3, odd channels
      {1, 24, 14, 14, 33, 3, 2, 1, 1, 1, 1, 1, 1, "", true, false},         // 3x3 stride 2 -> 7x7
      {1, 30, 13, 14, 70, 1, 2, 1, 0, 0, 0, 0, 1, "", true, true},          // 1x1 stride 2 (downsample)
      {1, 16, 7, 8, 20, 3, 1, 2, 2, 2, 2, 2, 1, "clip", false, true},       // dilated
      {1, 8, 8, 7, 24, 3, 1, 1, 0, 2, 1, 0, 1, "relu", false, false},       // asymmetric padding
      {1, 12, 5, 6, 18, 5, 1, 1, 2, 2, 2, 2, 1, "", true, false},           // 5x5
      {1, 10, 5, 3, 20, 3, 1, 4, 4, 4, 4, 4, 1, "relu", true, false},       // dilation wider than the map
      {1, 9, 6, 5, 16, 3, 1, 1, 2, 1, 0, 1, 1, "", false, true},            // rows shifted past the top
      {1, 200, 7, 7, 50, 3, 1, 1, 1, 1, 1, 1, 1, "relu", true, true},       // K = 1800: several K blocks
      {1, 1100, 7, 7, 40, 1, 1, 1, 0, 0, 0, 0, 1, "hardswish", true, true},  // 1x1, X read in place over K blocks
  };
  for (const Geo& g : cases) check(g, "conv_f32_pixmajor__", rng);
  // Every map above is under 60 pixels, the limit (5 panels) for the
  // narrowest kernel set (NEON, 12 wide); 14x14 = 196 is under it only for
  // 48-wide panels.
  // (12 input channels: too few for Winograd.)
  if (sgemm_ukernel(GetParam()).nr == 48)
    check({2, 12, 14, 14, 37, 3, 1, 1, 1, 1, 1, 1, 1, "hardswish", true, true}, "conv_f32_pixmajor__", rng);
  // The threads take whole channel panels: 512 channels are 11 panels of 48
  // (a 6 / 5 split) but 16 of 32, so AVX-512 takes its 12x32 kernel here;
  // 2048 are 43 of 48 against 64 of 32, and keep 8x48.
  const bool avx512 = GetParam() == IsaLevel::kAvx512;
  check({1, 24, 7, 7, 512, 1, 1, 1, 0, 0, 0, 0, 1, "relu", true, true},
        avx512 ? "conv_f32_pixmajor__gemm_f32_12x32__avx512" : "conv_f32_pixmajor__", rng);
  check({1, 24, 7, 7, 2048, 1, 1, 1, 0, 0, 0, 0, 1, "", true, false},
        avx512 ? "conv_f32_pixmajor__gemm_f32_8x48__avx512" : "conv_f32_pixmajor__", rng);
}

// 3x3 stride-1 layers on those maps with enough 2x2 tiles: Winograd F(2x2)
// with tiles as GEMM rows (AVX-512 only; the transforms on every set are
// tested against the reference in winograd_f23_test.cpp). Through the op,
// so the choice, the bias / residual inputs and the activations are covered.
TEST_P(ConvFastTest, WinogradPixelMajorSmallMaps) {
  if (sgemm_ukernel(GetParam()).nr != 48) GTEST_SKIP() << "14x14 is not a small map for this kernel set";
  std::mt19937 rng(27);
  const Geo cases[] = {
      {1, 64, 14, 14, 64, 3, 1, 1, 1, 1, 1, 1, 1, "relu", true, false},
      {2, 19, 14, 14, 37, 3, 1, 1, 1, 1, 1, 1, 1, "hardswish", true, true},
      {1, 32, 13, 15, 24, 3, 1, 1, 1, 1, 1, 1, 1, "clip", false, true},
      {1, 24, 14, 14, 40, 3, 1, 2, 2, 2, 2, 2, 1, "", true, false},  // dilated
  };
  for (const Geo& g : cases) check(g, "winograd_f23__", rng);
}

TEST_P(ConvFastTest, WinogradOddSizesDilationsEpilogues) {
  std::mt19937 rng(23);
  int i = 0;
  for (int64_t dil : {1, 2, 4})
    for (int64_t hw : {29, 34, 41}) {
      const int64_t c = i % 2 == 0 ? 19 : 64, oc = i % 3 == 0 ? 17 : 48;
      const int64_t pad = dil;  // "same" padding as in the LORT trunk
      const Geo g{i % 2 == 0 ? 1 : 2, c, hw, hw + 3, oc, 3, 1, dil, pad, pad, pad, pad, 1, kActs[i % 4], i % 2 == 1,
                  i % 3 == 1};
      check(g, "winograd_f43__", rng);
      ++i;
    }
  // Valid (no padding) and asymmetric padding.
  check({1, 20, 40, 33, 24, 3, 1, 1, 0, 0, 0, 0, 1, "", true, false}, "winograd_f43__", rng);
  check({1, 20, 40, 37, 24, 3, 1, 2, 1, 3, 2, 0, 1, "relu", true, true}, "winograd_f43__", rng);
}

TEST_P(ConvFastTest, WinogradDeepReduction) {
  // 1152 input channels x 9 taps: the regime of the PSP bottleneck. Its
  // transformed weights (5.3 MB) outgrow L2, so threads split it by stage.
  std::mt19937 rng(24);
  const Geo g{1, 1152, 24, 28, 32, 3, 1, 1, 1, 1, 1, 1, 1, "relu", true, false};
  check(g, "winograd_f43__", rng);
  EXPECT_EQ(kernel_name(g).find("/by-tiles"), std::string::npos) << kernel_name(g);
}

// Few channels and many tiles (ResNet's 64-channel 3x3 at 56x56): each
// thread takes a band of tile panels and runs all three steps on it. The
// bands' edges fall mid-image, blocks end short of a thread's share, and
// thread counts that divide the panels unevenly must still give the same
// bits. 48 channels keep U (332 KB) under any L2 we fall back to.
TEST_P(ConvFastTest, WinogradByTilesBandsAndEpilogues) {
  std::mt19937 rng(25);
  const Geo cases[] = {
      {1, 48, 56, 56, 48, 3, 1, 1, 1, 1, 1, 1, 1, "relu", true, true},
      {2, 24, 45, 51, 40, 3, 1, 2, 2, 2, 2, 2, 1, "clip", true, false},  // dilated: tiles of four phases
      {1, 17, 61, 38, 19, 3, 1, 1, 0, 1, 2, 0, 1, "hardswish", false, true},
  };
  for (const Geo& g : cases) {
    check(g, "winograd_f43__", rng);
    ASSERT_NE(kernel_name(g).find("/by-tiles"), std::string::npos) << describe(g) << ": " << kernel_name(g);
    std::mt19937 same(26);
    OpHarness h;
    build(h, g, same);
    std::string name;
    const auto two = h.run(GetParam(), 2, &name);
    for (int threads : {3, 5}) {
      const auto more = h.run(GetParam(), threads, &name);
      ASSERT_EQ(more.size(), two.size());
      EXPECT_EQ(0, std::memcmp(more.data(), two.data(), two.size() * sizeof(float)))
          << threads << " threads changed bits: " << describe(g);
    }
  }
}

// Image-input layers: a few channels, wide windows, strides 1-3, dilation,
// pads on any side, widths that end mid register tile (6 or 12 pixels) and
// channel counts that take each vector chunk (4, 2 and 1 vectors).
TEST_P(ConvFastTest, StemDirect) {
  std::mt19937 rng(31);
  const Geo cases[] = {
      {1, 3, 64, 58, 64, 7, 2, 1, 3, 3, 3, 3, 1, "relu", true, false},     // resnet50's, smaller
      {2, 3, 37, 41, 16, 3, 2, 1, 1, 1, 1, 1, 1, "hardswish", true, false}, // lraspp's
      {1, 1, 23, 29, 48, 5, 1, 1, 2, 0, 1, 2, 1, "", false, false},
      {1, 4, 19, 50, 112, 3, 3, 2, 0, 2, 2, 1, 1, "clip", true, true},
      {1, 2, 9, 13, 32, 7, 1, 1, 3, 3, 3, 3, 1, "relu", false, true},
      {1, 3, 30, 31, 80, 4, 2, 1, 1, 2, 2, 1, 1, "", true, false},
  };
  for (const Geo& g : cases) {
    const int lanes = stem_conv_kernels(GetParam()).channel_block;
    if (g.oc % lanes != 0) continue;
    check(g, "stemconv_f32__", rng);
    std::mt19937 same(32);
    OpHarness h;
    build(h, g, same);
    std::string name;
    const auto two = h.run(GetParam(), 2, &name);
    const auto three = h.run(GetParam(), 3, &name);
    EXPECT_EQ(0, std::memcmp(three.data(), two.data(), two.size() * sizeof(float))) << "3 threads: " << describe(g);
  }
  // Channels that are not whole vectors go to the implicit GEMM.
  if (stem_conv_kernels(GetParam()).channel_block > 1) {
    const Geo odd{1, 3, 20, 20, 18, 3, 1, 1, 1, 1, 1, 1, 1, "", true, false};
    check(odd, "conv_f32_igemm__", rng);
  }
}

TEST_P(ConvFastTest, Depthwise) {
  std::mt19937 rng(25);
  int i = 0;
  for (int64_t k : {3, 5})
    for (int64_t s : {1, 2})
      for (int64_t d : {1, 2}) {
        const int64_t c = 7 + 9 * i, pad = d * (k - 1) / 2;
        const Geo g{2, c, 13 + i, 19 + 2 * i, c, k, s, d, pad, pad + (i % 2), pad, pad, c, kActs[i % 4], true,
                    i % 2 == 0};
        check(g, "dwconv_f32__", rng);
        ++i;
      }
  // Rows long enough for several vector blocks of the stride-2 path, plus a tail.
  check({1, 24, 40, 71, 24, 3, 2, 1, 1, 1, 1, 1, 24, "relu", true, false}, "dwconv_f32__", rng);
  check({1, 16, 33, 100, 16, 5, 2, 1, 2, 2, 2, 2, 16, "hardswish", true, true}, "dwconv_f32__", rng);
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ConvFastTest);
INSTANTIATE_TEST_SUITE_P(AllIsas, ConvFastTest, ::testing::ValuesIn(runnable_isas(false)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_label(i.param)); });

}  // namespace
}  // namespace synet
