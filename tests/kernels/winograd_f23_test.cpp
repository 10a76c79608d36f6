// Winograd F(2x2,3x3) in the pixel-major form (conv_winograd_pixel_major_kernel.cpp)
// against the direct reference convolution, on every kernel set this CPU
// runs, and the gather table both Winograd forms read their patches with. The kernel is made directly: the algorithm choice only takes it on
// AVX-512 (conv_fast_test's AlgorithmChoice), but its transforms are built
// for every set.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "common/winograd_f23.h"
#include "kernel_test_util.h"
#include "ops/compute/conv_fast.h"
#include "platform/cpu_features.h"
#include "ref/conv_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)

struct Case {
  int64_t n, c, h, w, oc, dil, pad_t, pad_l, pad_b, pad_r;
  ConvActivation act;
  bool bias, residual;
};

ConvParams params(const Case& k) {
  ConvParams p;
  p.batch = k.n;
  p.in_c = k.c;
  p.in_h = k.h;
  p.in_w = k.w;
  p.out_c = k.oc;
  p.kernel_h = p.kernel_w = 3;
  p.dilation_h = p.dilation_w = k.dil;
  p.pad_top = k.pad_t;
  p.pad_left = k.pad_l;
  p.out_h = k.h + k.pad_t + k.pad_b - 2 * k.dil;
  p.out_w = k.w + k.pad_l + k.pad_r - 2 * k.dil;
  p.activation = k.act;
  p.clip_min = -0.3f;
  p.clip_max = 0.6f;
  return p;
}

struct Tensors {
  std::vector<float> x, w, bias, residual;
};

using KernelFactory = std::unique_ptr<Kernel> (*)(const ConvParams&, const float*, const KernelConfig&);

std::vector<float> run_kernel(const ConvParams& p, const Tensors& t, IsaLevel isa, int threads,
                              KernelFactory make = compute::make_conv_winograd_pixel_major) {
  KernelConfig cfg;
  cfg.isa = isa;
  cfg.num_threads = threads;
  cfg.cpu = &cpu_features();
  auto kernel = make(p, t.w.data(), cfg);
  const Shape xs{p.batch, p.in_c, p.in_h, p.in_w}, ys{p.batch, p.out_c, p.out_h, p.out_w};
  std::vector<TensorRef> ins = {{DType::kFloat32, xs, const_cast<float*>(t.x.data())},
                                {DType::kFloat32, Shape{p.out_c, p.in_c, 3, 3}, const_cast<float*>(t.w.data())}};
  std::vector<float> bias_or_zero = t.bias.empty() ? std::vector<float>(static_cast<size_t>(p.out_c), 0.f) : t.bias;
  if (!t.bias.empty() || !t.residual.empty()) ins.push_back({DType::kFloat32, Shape{p.out_c}, bias_or_zero.data()});
  if (!t.residual.empty()) ins.push_back({DType::kFloat32, ys, const_cast<float*>(t.residual.data())});
  std::vector<float> y(static_cast<size_t>(ys.numel()), std::nanf(""));
  TensorRef out{DType::kFloat32, ys, y.data()};
  Scratch scratch(kernel->scratch_bytes());
  ThreadPool pool(threads);
  KernelArgs args;
  args.inputs = ins;
  args.outputs = std::span<const TensorRef>(&out, 1);
  args.scratch = scratch.get();
  args.pool = &pool;
  EXPECT_TRUE(kernel->run(args).ok());
  return y;
}

std::vector<float> run_ref(const ConvParams& p, const Tensors& t) {
  std::vector<float> y(static_cast<size_t>(p.batch * p.out_c * p.out_h * p.out_w));
  conv2d_f32_ref(p, t.x.data(), t.w.data(), t.bias.empty() ? nullptr : t.bias.data(),
                 t.residual.empty() ? nullptr : t.residual.data(), y.data(), nullptr);
  return y;
}

Tensors make_tensors(const ConvParams& p, const Case& k, std::mt19937& rng) {
  Tensors t;
  t.x = randv(static_cast<size_t>(p.batch * p.in_c * p.in_h * p.in_w), rng);
  t.w = randv(static_cast<size_t>(p.out_c * p.in_c * 9), rng);
  if (k.bias) t.bias = randv(static_cast<size_t>(p.out_c), rng);
  if (k.residual) t.residual = randv(static_cast<size_t>(p.batch * p.out_c * p.out_h * p.out_w), rng);
  return t;
}

class WinogradF23Test : public ::testing::TestWithParam<IsaLevel> {
 protected:
  void SetUp() override {
    if (!cpu_runs(GetParam())) GTEST_SKIP() << "this CPU lacks " << isa_label(GetParam());
  }
};

TEST_P(WinogradF23Test, MatchesDirectConvolution) {
  std::mt19937 rng(31);
  const Case cases[] = {
      {1, 256, 14, 14, 256, 1, 1, 1, 1, 1, ConvActivation::kRelu, true, false},   // resnet50 layer3
      {2, 19, 14, 14, 37, 1, 1, 1, 1, 1, ConvActivation::kHardSwish, true, true},  // odd channels, batch 2
      {1, 16, 13, 11, 17, 1, 1, 1, 1, 1, ConvActivation::kClip, false, true},     // odd map: partial tiles
      {1, 24, 12, 15, 40, 2, 2, 2, 2, 2, ConvActivation::kNone, true, false},     // dilated
      {1, 20, 9, 10, 33, 1, 0, 2, 1, 0, ConvActivation::kRelu, false, false},     // asymmetric padding
      {1, 18, 8, 8, 16, 1, 0, 0, 0, 0, ConvActivation::kNone, true, true},        // valid
      {1, 16, 5, 6, 20, 3, 3, 3, 3, 3, ConvActivation::kRelu, true, false},       // dilation near the map size
  };
  for (const Case& k : cases) {
    const ConvParams p = params(k);
    const Tensors t = make_tensors(p, k, rng);
    const auto want = run_ref(p, t);
    const auto one = run_kernel(p, t, GetParam(), 1);
    const auto three = run_kernel(p, t, GetParam(), 3);
    char what[96];
    std::snprintf(what, sizeof(what), "c%ld %ldx%ld oc%ld d%ld", static_cast<long>(k.c), static_cast<long>(k.h),
                  static_cast<long>(k.w), static_cast<long>(k.oc), static_cast<long>(k.dil));
    ASSERT_EQ(one.size(), want.size());
    EXPECT_EQ(0, std::memcmp(one.data(), three.data(), one.size() * sizeof(float))) << "threads changed bits: " << what;
    // Inputs in [-1, 1]: an output sums K = 9c products. F(2x2)'s transform
    // coefficients are 0, ±1, ±1/2, so its rounding lies between direct
    // summation's and F(4x4)'s (conv_fast_test: 4e-5 sqrt(K)); measured
    // <= 2.3e-6 sqrt(K) (the 256-channel case), bound ~4x that.
    const double tol = 1e-5 * std::sqrt(9.0 * static_cast<double>(k.c));
    double max_err = 0;
    for (size_t i = 0; i < want.size(); ++i) max_err = std::max(max_err, std::fabs(double(one[i]) - want[i]));
    EXPECT_LE(max_err, tol) << what;
    EXPECT_GE(cosine(one, want), 0.99999) << what;
  }
}

// Padding is zeroed by select, not by multiplying the gathered value (which
// reads the plane's first element there) by 0: an Inf at (0, 0) reaches only
// the tile whose patch holds it, never every border tile. The F(4x4) input
// transform gathers from the same kind of table (tile 4x4, map 24x24).
TEST_P(WinogradF23Test, PaddingStaysZeroNextToInf) {
  struct Form {
    KernelFactory make;
    int64_t tile, hw;
  };
  for (const Form& f : {Form{compute::make_conv_winograd_pixel_major, 2, 14}, Form{compute::make_conv_winograd, 4, 24}}) {
    std::mt19937 rng(32);
    const Case k{1, 16, f.hw, f.hw, 16, 1, 1, 1, 1, 1, ConvActivation::kNone, true, false};
    const ConvParams p = params(k);
    Tensors t = make_tensors(p, k, rng);
    t.x[0] = std::numeric_limits<float>::infinity();
    const auto y = run_kernel(p, t, GetParam(), 2, f.make);
    for (int64_t oc = 0; oc < p.out_c; ++oc)
      for (int64_t oy = 0; oy < p.out_h; ++oy)
        for (int64_t ox = 0; ox < p.out_w; ++ox) {
          if (oy < f.tile && ox < f.tile) continue;  // the tile at (0, 0)
          const float v = y[static_cast<size_t>((oc * p.out_h + oy) * p.out_w + ox)];
          ASSERT_TRUE(std::isfinite(v)) << "tile " << f.tile << " oc " << oc << " at " << oy << "," << ox;
        }
  }
}

// The gather table: every in-map patch value of a tile at its plane offset,
// padding and lanes past the last tile at offset 0 with keep 0.
TEST(WinogradF23Table, OffsetsAndPadding) {
  ConvParams p = params({1, 16, 5, 7, 16, 1, 1, 1, 1, 1, ConvActivation::kNone, false, false});
  const int64_t n = winograd_f23_tiles(p, nullptr, 0);
  ASSERT_EQ(n, 3 * 4);
  std::vector<WinoTile> tiles(static_cast<size_t>(n));
  winograd_f23_tiles(p, tiles.data(), n);
  const WinoGeometry g{p.in_h, p.in_w, p.out_h, p.out_w, 1, 1};
  const int64_t ld = 16;
  std::vector<int32_t> idx(static_cast<size_t>(ld * 16));
  std::vector<float> keep(idx.size());
  winograd_gather_table(g, tiles.data(), n, ld, kWino23Alpha, idx.data(), keep.data());
  for (int64_t t = 0; t < ld; ++t)
    for (int q = 0; q < 16; ++q) {
      const size_t at = static_cast<size_t>(q * 16 + t);
      if (t >= n) {
        EXPECT_EQ(keep[at], 0.f);
        EXPECT_EQ(idx[at], 0);
        continue;
      }
      const int64_t y = tiles[t].iy + q / 4, x = tiles[t].ix + q % 4;
      const bool inside = y >= 0 && y < p.in_h && x >= 0 && x < p.in_w;
      EXPECT_EQ(keep[at], inside ? 1.f : 0.f) << t << " " << q;
      EXPECT_EQ(idx[at], inside ? y * p.in_w + x : 0) << t << " " << q;
    }
}

INSTANTIATE_TEST_SUITE_P(AllIsas, WinogradF23Test, ::testing::ValuesIn(runnable_isas(false)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_label(i.param)); });

}  // namespace
}  // namespace synet
