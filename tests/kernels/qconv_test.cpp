// INT8 convolution (kernels/common/qconv.*) against a naive direct int8
// convolution (qconv2d_ref) for every QGEMM micro-kernel this CPU runs, the
// sub-feature fallbacks included: random shapes with padding, stride,
// dilation and groups (1x1, implicit GEMM and depthwise paths), zero points
// that make the padding value matter, residual and float outputs, 1 vs 3
// threads. Equality is exact (bytes / float bits).
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/qconv.h"
#include "kernel_test_util.h"
#include "qkernel_variants.h"
#include "ref/qconv_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)

using Variant = QVariant;
const auto variants = qkernel_variants;

struct Case {
  ConvParams p;
  int32_t in_zp = 0;
  std::vector<uint8_t> x, res;
  std::vector<int8_t> w;
  std::vector<float> scale, bias;
  QgemmEpilogue ep;
};

int64_t out_dim(int64_t in, int64_t k, int64_t s, int64_t d, int64_t pad0, int64_t pad1) {
  return (in + pad0 + pad1 - d * (k - 1) - 1) / s + 1;
}

// kind: 0 u8, 1 u8 + ReLU clamp, 2 u8 + residual, 3 f32, 4 f32 + ReLU.
// extra_bottom: bottom padding beyond `pad` (0: the "same" convolutions of
// the models, which take the window packer of ref/qwindow_ref.h).
Case make(int64_t batch, int64_t c, int64_t h, int64_t wd, int64_t oc, int64_t k, int64_t stride, int64_t dil,
          int64_t pad, int64_t group, int32_t in_zp, int kind, std::mt19937& rng, int64_t extra_bottom = 1) {
  Case t;
  ConvParams& p = t.p;
  p.batch = batch;
  p.in_c = c;
  p.in_h = h;
  p.in_w = wd;
  p.out_c = oc;
  p.kernel_h = p.kernel_w = k;
  p.stride_h = p.stride_w = stride;
  p.dilation_h = p.dilation_w = dil;
  p.pad_top = p.pad_left = pad;
  p.group = group;
  // Asymmetric bottom/right padding (pad + 1) exercises the edge runs.
  p.out_h = out_dim(h, k, stride, dil, pad, pad + (pad > 0 ? extra_bottom : 0));
  p.out_w = out_dim(wd, k, stride, dil, pad, pad);
  t.in_zp = in_zp;
  std::uniform_int_distribution<int> bd(0, 255), wdist(-127, 127);
  t.x.resize(static_cast<size_t>(batch * c * h * wd));
  for (auto& v : t.x) v = static_cast<uint8_t>(bd(rng));
  t.w.resize(static_cast<size_t>(oc * (c / group) * k * k));
  for (auto& v : t.w) v = static_cast<int8_t>(wdist(rng));
  const int64_t ysize = batch * oc * p.out_h * p.out_w;
  t.res.resize(static_cast<size_t>(ysize));
  for (auto& v : t.res) v = static_cast<uint8_t>(bd(rng));
  const float kk = static_cast<float>((c / group) * k * k);
  std::uniform_real_distribution<float> sd(0.3f, 3.f), bias_d(-20.f, 20.f);
  for (int64_t i = 0; i < oc; ++i) {
    t.scale.push_back(sd(rng) * 50.f / (std::sqrt(kk) * 73.f * 74.f));
    t.bias.push_back(bias_d(rng));
  }
  t.ep.scale = t.scale.data();
  t.ep.bias = t.bias.data();
  t.ep.out_zp = 100;
  if (kind == 1) t.ep.out_min = 100;
  if (kind == 2) {
    t.ep.residual = t.res.data();
    t.ep.res_zp = 30;
    t.ep.res_scale = 0.6f;
  }
  if (kind >= 3) t.ep.out = QOutType::kF32;
  t.ep.relu = kind == 4;
  return t;
}

size_t y_bytes(const Case& t) {
  return static_cast<size_t>(t.p.batch * t.p.out_c * t.p.out_h * t.p.out_w) *
         (t.ep.out == QOutType::kF32 ? sizeof(float) : 1);
}

std::vector<uint8_t> run_ref(const Case& t) {
  std::vector<uint8_t> y(y_bytes(t), 0xCD);
  QgemmEpilogue ep = t.ep;
  ep.c = y.data();
  qconv2d_ref(t.p, t.x.data(), t.in_zp, t.w.data(), ep);
  return y;
}

std::vector<uint8_t> run_fast(const Variant& v, const Case& t, int threads, std::string* name) {
  QConv conv;
  const Status st = qconv_create(t.p, t.w.data(), t.in_zp, v.isa, &cpu_features(), threads, &conv, v.allow_dot);
  EXPECT_TRUE(st.ok()) << st.to_string();
  if (!st.ok()) return {};
  *name = conv.name();
  std::vector<uint8_t> y(y_bytes(t), 0xCD);
  QgemmEpilogue ep = t.ep;
  ep.c = y.data();
  Scratch scratch(conv.scratch_bytes() + 64);
  auto* s = reinterpret_cast<std::byte*>((reinterpret_cast<uintptr_t>(scratch.get()) + 63) & ~uintptr_t{63});
  ThreadPool pool(threads);
  qconv_run(conv, t.x.data(), ep, s, &pool);
  return y;
}

std::string describe(const Variant& v, const Case& t, const std::string& algo) {
  std::ostringstream os;
  PrintTo(v.isa, &os);
  const ConvParams& p = t.p;
  os << "/" << algo << " n" << p.batch << " c" << p.in_c << " " << p.in_h << "x" << p.in_w << " oc" << p.out_c
     << " k" << p.kernel_h << " s" << p.stride_h << " d" << p.dilation_h << " pad" << p.pad_top << " g" << p.group
     << " zp" << t.in_zp;
  return os.str();
}

void check(const Variant& v, const Case& t, int threads, const char* want_algo) {
  const auto want = run_ref(t);
  std::string name;
  const auto got = run_fast(v, t, threads, &name);
  const std::string what = describe(v, t, name) + " threads " + std::to_string(threads);
  if (want_algo != nullptr) {
    EXPECT_EQ(name.rfind(want_algo, 0), 0u) << what;
  }
  ASSERT_EQ(got.size(), want.size()) << what;
  const size_t elem = t.ep.out == QOutType::kF32 ? 4 : 1;
  size_t bad = 0;
  for (size_t i = 0; i < want.size() / elem; ++i)
    if (std::memcmp(got.data() + i * elem, want.data() + i * elem, elem) != 0 && bad++ < 3)
      ADD_FAILURE() << what << ": element " << i << " differs";
  EXPECT_EQ(bad, 0u) << what;
}

TEST(QconvKernels, PointwiseAndImplicitFixedShapes) {
  std::mt19937 rng(1);
  for (const Variant& v : variants()) {
    check(v, make(1, 37, 9, 11, 29, 1, 1, 1, 0, 1, 128, 0, rng), 1, "qconv_1x1");
    check(v, make(2, 16, 7, 13, 50, 1, 1, 1, 0, 2, 3, 2, rng), 3, "qconv_1x1");
    check(v, make(1, 16, 9, 8, 24, 1, 2, 1, 0, 1, 255, 3, rng), 1, "qconv_implicit");   // strided 1x1
    check(v, make(1, 13, 10, 12, 19, 3, 1, 1, 1, 1, 255, 1, rng), 1, "qconv_implicit");  // zero point != 0: pad matters
    check(v, make(1, 8, 15, 17, 16, 3, 1, 2, 2, 1, 77, 2, rng), 3, "qconv_implicit");    // dilation 2
    check(v, make(1, 12, 20, 19, 12, 3, 1, 4, 4, 1, 200, 0, rng), 1, "qconv_implicit");  // dilation 4
    check(v, make(1, 3, 23, 29, 16, 7, 2, 1, 3, 1, 0, 4, rng), 1, "qconv_s2d");          // the stem
    check(v, make(2, 12, 9, 9, 18, 3, 2, 1, 1, 3, 128, 2, rng), 3, "qconv_implicit");    // groups
    check(v, make(1, 300, 6, 7, 9, 3, 1, 1, 1, 1, 90, 0, rng), 1, "qconv_implicit");     // K = 2700: split K
  }
}

// Stride 1, output as large as the input, in_c / group % 4 == 0: the B panel
// is a masked window of each plane (AVX-512) instead of a row gather. Planes
// narrower and shorter than a panel (a panel spans many rows), pixel counts
// that leave a partial last panel, a single pixel, dilations 1, 2, 4, 5x5,
// split K, groups, every output form and zero points that make the pad matter.
TEST(QconvKernels, SameSizeStrideOneShapes) {
  std::mt19937 rng(4);
  for (const Variant& v : variants()) {
    check(v, make(1, 16, 30, 40, 24, 3, 1, 1, 1, 1, 200, 2, rng, 0), 3, "qconv_implicit");
    check(v, make(1, 8, 7, 13, 19, 3, 1, 2, 2, 1, 255, 0, rng, 0), 1, "qconv_implicit");
    check(v, make(1, 12, 15, 17, 16, 3, 1, 4, 4, 1, 77, 1, rng, 0), 3, "qconv_implicit");
    check(v, make(1, 4, 5, 3, 9, 3, 1, 1, 1, 1, 128, 3, rng, 0), 1, "qconv_implicit");
    check(v, make(1, 4, 1, 1, 7, 3, 1, 1, 1, 1, 31, 4, rng, 0), 1, "qconv_implicit");
    check(v, make(2, 20, 9, 11, 13, 5, 1, 1, 2, 1, 3, 2, rng, 0), 3, "qconv_implicit");
    check(v, make(1, 16, 6, 9, 10, 3, 1, 1, 1, 2, 250, 0, rng, 0), 3, "qconv_implicit");  // groups of 8
    check(v, make(1, 400, 5, 7, 9, 3, 1, 1, 1, 1, 90, 2, rng, 0), 1, "qconv_implicit");   // K = 3600: split K
    check(v, make(1, 24, 3, 30, 11, 3, 1, 1, 0, 1, 140, 0, rng, 0), 1, "qconv_implicit");  // no padding: out_h < in_h
  }
}

// Stride-2 stems through space-to-depth (common/qconv_s2d.h): 1-4 input
// channels, 5x5 and 7x7, odd and even sizes (the rearranged image's last row
// and column are padding), planes narrower than a panel, batch 2, every
// output form, a zero point that makes the padding matter. A stem with
// other padding, 6 channels or a 3x3 kernel keeps the gatherer.
TEST(QconvKernels, SpaceToDepthStems) {
  std::mt19937 rng(6);
  for (const Variant& v : variants()) {
    check(v, make(1, 3, 24, 32, 16, 7, 2, 1, 3, 1, 128, 0, rng, 0), 3, "qconv_s2d");
    check(v, make(2, 3, 23, 29, 10, 7, 2, 1, 3, 1, 200, 2, rng, 0), 1, "qconv_s2d");
    check(v, make(1, 1, 9, 70, 8, 7, 2, 1, 3, 1, 255, 1, rng, 0), 3, "qconv_s2d");
    check(v, make(1, 4, 13, 7, 24, 5, 2, 1, 2, 1, 37, 3, rng, 0), 1, "qconv_s2d");
    check(v, make(1, 2, 1, 1, 5, 7, 2, 1, 3, 1, 9, 4, rng, 0), 1, "qconv_s2d");
    check(v, make(1, 3, 24, 32, 16, 7, 2, 1, 2, 1, 128, 0, rng, 0), 1, "qconv_implicit");  // pad 2
    check(v, make(1, 6, 12, 12, 8, 7, 2, 1, 3, 1, 128, 0, rng, 0), 1, "qconv_implicit");   // 6 channels
    check(v, make(1, 3, 12, 12, 8, 3, 2, 1, 1, 1, 128, 0, rng, 0), 1, "qconv_implicit");   // 3x3
  }
}

// Stride 2 over rows wide enough for the gatherer's 16-byte every-other-byte
// copies (and their scalar ends, and the row's last bytes): a 7x7 stem that
// space-to-depth does not take, 3x3 and 1x1 downsampling.
TEST(QconvKernels, WideStrideTwoRows) {
  std::mt19937 rng(5);
  for (const Variant& v : variants()) {
    check(v, make(1, 5, 11, 97, 16, 7, 2, 1, 3, 1, 128, 0, rng), 3, "qconv_implicit");  // 5 channels: not s2d
    check(v, make(1, 8, 6, 70, 12, 3, 2, 1, 1, 1, 201, 2, rng), 1, "qconv_implicit");
    check(v, make(1, 16, 5, 66, 24, 1, 2, 1, 0, 1, 9, 3, rng), 3, "qconv_implicit");
    check(v, make(1, 4, 4, 130, 8, 3, 2, 2, 2, 1, 255, 1, rng), 1, "qconv_implicit");
  }
}

TEST(QconvKernels, DepthwiseFixedShapes) {
  std::mt19937 rng(2);
  for (const Variant& v : variants()) {
    check(v, make(1, 21, 15, 20, 21, 3, 1, 1, 1, 21, 128, 0, rng), 1, "qconv_dw3x3");
    check(v, make(2, 17, 11, 9, 17, 3, 2, 1, 1, 17, 255, 2, rng), 3, "qconv_dw3x3");
    check(v, make(1, 8, 13, 40, 8, 3, 1, 2, 2, 8, 5, 1, rng), 1, "qconv_dw3x3");
    check(v, make(1, 5, 4, 3, 5, 3, 1, 1, 0, 5, 60, 3, rng), 1, "qconv_dw3x3");
    check(v, make(1, 5, 1, 1, 5, 3, 1, 1, 1, 5, 60, 4, rng), 3, "qconv_dw3x3");
  }
}

TEST(QconvKernels, RandomShapes) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> small(1, 6), hw(1, 19), zp(0, 255);
  for (const Variant& v : variants()) {
    for (int iter = 0; iter < 25; ++iter) {
      const int64_t k = 1 + 2 * (small(rng) % 3);  // 1, 3, 5
      const int64_t stride = 1 + small(rng) % 2, dil = 1 + small(rng) % 3;
      const int64_t pad = small(rng) % (dil * (k - 1) / 2 + 1 + 1);
      const int64_t group = iter % 4 == 0 ? 2 : 1;
      const int64_t c = group * small(rng) * 3, oc = group * (small(rng) * 5 + iter % 3);
      int64_t h = hw(rng) + dil * (k - 1), w = hw(rng) + dil * (k - 1);
      const int32_t z = iter % 5 == 0 ? 255 : zp(rng);
      Case t = make(1 + iter % 2, c, h, w, oc, k, stride, dil, pad, group, z, iter % 5, rng);
      if (t.p.out_h < 1 || t.p.out_w < 1) continue;
      check(v, t, iter % 2 == 0 ? 1 : 3, nullptr);
    }
  }
}

TEST(QconvKernels, RejectsReductionBeyondExactInt32) {
  ConvParams p;
  p.in_c = 8000;
  p.out_c = 4;
  p.kernel_h = p.kernel_w = 3;
  p.in_h = p.in_w = p.out_h = p.out_w = 3;
  p.pad_top = p.pad_left = 1;
  std::vector<int8_t> w(static_cast<size_t>(4 * 8000 * 9));
  QConv conv;
  const Status st = qconv_create(p, w.data(), 0, IsaLevel::kScalar, nullptr, 1, &conv);
  EXPECT_EQ(st.code(), StatusCode::kUnsupported);
}

}  // namespace
}  // namespace synet
