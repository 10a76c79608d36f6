// The direct stem kernel (conv_stem_kernel.cpp) built on the portable
// one-lane kernel set, against the reference convolution. The algorithm
// choice never gives a stem to kScalar, and the SIMD sets are tested through
// conv_create in conv_fast_test's StemDirect; the portable set is what a
// binary without a set's kernels falls back to, so it is made directly here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "common/stem_conv.h"
#include "kernel_test_util.h"
#include "ops/compute/conv_fast.h"
#include "platform/cpu_features.h"
#include "ref/conv_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)

struct StemCase {
  int64_t c, h, w, oc, k, stride, dil, pad_t, pad_l, pad_b, pad_r;
  ConvActivation act;
  bool bias, residual;
};

ConvParams params(const StemCase& s) {
  ConvParams p;
  p.batch = 1;
  p.in_c = s.c;
  p.in_h = s.h;
  p.in_w = s.w;
  p.out_c = s.oc;
  p.kernel_h = p.kernel_w = s.k;
  p.stride_h = p.stride_w = s.stride;
  p.dilation_h = p.dilation_w = s.dil;
  p.pad_top = s.pad_t;
  p.pad_left = s.pad_l;
  p.out_h = (s.h + s.pad_t + s.pad_b - s.dil * (s.k - 1) - 1) / s.stride + 1;
  p.out_w = (s.w + s.pad_l + s.pad_r - s.dil * (s.k - 1) - 1) / s.stride + 1;
  p.activation = s.act;
  p.clip_min = -0.4f;
  p.clip_max = 0.7f;
  return p;
}

std::vector<float> run_stem(const ConvParams& p, const std::vector<float>& x, const std::vector<float>& w,
                            const std::vector<float>& bias, const std::vector<float>& residual, int threads,
                            std::string* name) {
  KernelConfig cfg;
  cfg.isa = IsaLevel::kScalar;  // stem_conv_kernels(kScalar): the portable set
  cfg.num_threads = threads;
  cfg.cpu = &cpu_features();
  auto kernel = compute::make_conv_stem(p, w.data(), cfg);
  *name = kernel->name();
  const Shape xs{p.batch, p.in_c, p.in_h, p.in_w}, ys{p.batch, p.out_c, p.out_h, p.out_w};
  std::vector<TensorRef> ins = {{DType::kFloat32, xs, const_cast<float*>(x.data())},
                                {DType::kFloat32, Shape{p.out_c, p.in_c, p.kernel_h, p.kernel_w},
                                 const_cast<float*>(w.data())}};
  std::vector<float> bias_or_zero = bias.empty() ? std::vector<float>(static_cast<size_t>(p.out_c), 0.f) : bias;
  if (!bias.empty() || !residual.empty()) ins.push_back({DType::kFloat32, Shape{p.out_c}, bias_or_zero.data()});
  if (!residual.empty()) ins.push_back({DType::kFloat32, ys, const_cast<float*>(residual.data())});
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

TEST(StemConvPortable, MatchesReferenceOnAnyThreadCount) {
  const int block = stem_conv_kernels_portable().channel_block;
  const StemCase cases[] = {
      {3, 64, 58, 64, 7, 2, 1, 3, 3, 3, 3, ConvActivation::kRelu, true, false},      // resnet50's, smaller
      {3, 37, 41, 16, 3, 2, 1, 1, 1, 1, 1, ConvActivation::kHardSwish, true, false},  // lraspp's
      {1, 23, 29, 48, 5, 1, 1, 2, 0, 1, 2, ConvActivation::kNone, false, false},
      {4, 19, 50, 112, 3, 3, 2, 0, 2, 2, 1, ConvActivation::kClip, true, true},
      {2, 9, 13, 32, 7, 1, 1, 3, 3, 3, 3, ConvActivation::kRelu, false, true},
  };
  std::mt19937 rng(33);
  for (const StemCase& s : cases) {
    const ConvParams p = params(s);
    if (p.out_c % block != 0) continue;
    const auto x = randv(static_cast<size_t>(p.in_c * p.in_h * p.in_w), rng);
    const auto w = randv(static_cast<size_t>(p.out_c * p.in_c * p.kernel_h * p.kernel_w), rng);
    const auto bias = s.bias ? randv(static_cast<size_t>(p.out_c), rng) : std::vector<float>{};
    const auto residual = s.residual ? randv(static_cast<size_t>(p.out_c * p.out_h * p.out_w), rng)
                                     : std::vector<float>{};
    std::vector<float> want(static_cast<size_t>(p.out_c * p.out_h * p.out_w));
    conv2d_f32_ref(p, x.data(), w.data(), bias.empty() ? nullptr : bias.data(),
                   residual.empty() ? nullptr : residual.data(), want.data(), nullptr);
    std::string name;
    const auto one = run_stem(p, x, w, bias, residual, 1, &name);
    EXPECT_NE(name.find("portable"), std::string::npos) << name;
    const double k = static_cast<double>(p.in_c * p.kernel_h * p.kernel_w);
    int bad = 0;
    for (size_t i = 0; i < want.size() && bad < 5; ++i) {
      if (!(std::fabs(one[i] - want[i]) <= 3e-6 * std::sqrt(k) * 4)) {
        ++bad;
        ADD_FAILURE() << "case " << s.c << "x" << s.h << "x" << s.w << " k" << s.k << " s" << s.stride << ": y[" << i
                      << "] = " << one[i] << ", want " << want[i];
      }
    }
    for (int threads : {2, 3}) {
      const auto more = run_stem(p, x, w, bias, residual, threads, &name);
      EXPECT_EQ(0, std::memcmp(more.data(), one.data(), one.size() * sizeof(float))) << threads << " threads";
    }
  }
}

}  // namespace
}  // namespace synet
