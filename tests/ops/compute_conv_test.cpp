#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

struct ConvCase {
  int64_t n, c, h, w, oc, kh, kw, group;
  int64_t sh, sw, dh, dw;
  int64_t pt, pl, pb, pr;
  bool bias;
};

// Straight from the ONNX definition, in double, with explicit pads.
std::vector<double> naive_conv(const ConvCase& k, const std::vector<float>& x, const std::vector<float>& w,
                               const std::vector<float>& b, int64_t oh_n, int64_t ow_n) {
  std::vector<double> y(static_cast<size_t>(k.n * k.oc * oh_n * ow_n));
  const int64_t icg = k.c / k.group, ocg = k.oc / k.group;
  for (int64_t n = 0; n < k.n; ++n)
    for (int64_t o = 0; o < k.oc; ++o)
      for (int64_t oh = 0; oh < oh_n; ++oh)
        for (int64_t ow = 0; ow < ow_n; ++ow) {
          double acc = k.bias ? b[static_cast<size_t>(o)] : 0.0;
          const int64_t g = o / ocg;
          for (int64_t ic = 0; ic < icg; ++ic)
            for (int64_t i = 0; i < k.kh; ++i)
              for (int64_t j = 0; j < k.kw; ++j) {
                const int64_t ih = oh * k.sh - k.pt + i * k.dh, iw = ow * k.sw - k.pl + j * k.dw;
                if (ih < 0 || ih >= k.h || iw < 0 || iw >= k.w) continue;
                const int64_t c = g * icg + ic;
                acc += static_cast<double>(x[static_cast<size_t>(((n * k.c + c) * k.h + ih) * k.w + iw)]) *
                       w[static_cast<size_t>(((o * icg + ic) * k.kh + i) * k.kw + j)];
              }
          y[static_cast<size_t>(((n * k.oc + o) * oh_n + oh) * ow_n + ow)] = acc;
        }
  return y;
}

void run_case(const ConvCase& k, uint32_t seed) {
  SCOPED_TRACE(::testing::Message() << "case seed " << seed << " c=" << k.c << " oc=" << k.oc << " g=" << k.group
                                    << " k=" << k.kh << "x" << k.kw << " s=" << k.sh << "," << k.sw
                                    << " d=" << k.dh << "," << k.dw);
  const auto x = testing::random_floats(static_cast<size_t>(k.n * k.c * k.h * k.w), seed);
  const auto w = testing::random_floats(static_cast<size_t>(k.oc * (k.c / k.group) * k.kh * k.kw), seed + 1);
  const auto b = testing::random_floats(static_cast<size_t>(k.oc), seed + 2);
  const int64_t oh = (k.h + k.pt + k.pb - ((k.kh - 1) * k.dh + 1)) / k.sh + 1;
  const int64_t ow = (k.w + k.pl + k.pr - ((k.kw - 1) * k.dw + 1)) / k.sw + 1;
  std::vector<float> y1;
  for (int threads : {1, 3}) {
    OpTest t(OpType::kConv);
    t.input({k.n, k.c, k.h, k.w}, x).input({k.oc, k.c / k.group, k.kh, k.kw}, w, true);
    if (k.bias) t.input({k.oc}, b, true);
    t.node().set_attr_int("group", k.group);
    t.node().set_attr_ints("strides", {k.sh, k.sw});
    t.node().set_attr_ints("dilations", {k.dh, k.dw});
    t.node().set_attr_ints("pads", {k.pt, k.pl, k.pb, k.pr});
    ASSERT_TRUE(t.run(threads).ok()) << t.run(threads).to_string();
    ASSERT_EQ(t.out_info().shape, (Shape{k.n, k.oc, oh, ow}));
    if (threads == 1) {
      testing::expect_near_all(t.out(), naive_conv(k, x, w, b, oh, ow));
      y1 = t.out();
    } else {
      testing::expect_bit_identical(y1, t.out());
    }
  }
}

TEST(ComputeConv, FixedShapes) {
  // n c h w oc kh kw g  sh sw dh dw  pt pl pb pr bias
  const ConvCase cases[] = {
      {1, 3, 7, 9, 5, 3, 3, 1, 1, 1, 1, 1, 1, 1, 1, 1, true},      // plain 3x3 same
      {2, 4, 11, 6, 8, 3, 3, 2, 2, 2, 1, 1, 1, 1, 1, 1, true},     // groups, stride 2
      {1, 6, 9, 10, 6, 3, 3, 6, 1, 1, 1, 1, 1, 1, 1, 1, false},    // depthwise
      {1, 6, 13, 12, 12, 3, 3, 6, 2, 2, 1, 1, 0, 1, 2, 0, true},   // depthwise multiplier 2, asym pads
      {1, 3, 15, 17, 4, 3, 3, 1, 1, 1, 2, 2, 2, 2, 2, 2, true},    // dilation 2
      {1, 2, 19, 21, 3, 3, 3, 1, 1, 1, 4, 4, 4, 3, 4, 5, false},   // dilation 4
      {1, 5, 8, 8, 7, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, true},      // 1x1
      {3, 3, 5, 7, 2, 5, 2, 1, 3, 1, 1, 3, 2, 0, 1, 3, true},      // odd everything
      {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, false},     // tiny
      {1, 2, 4, 4, 3, 3, 3, 1, 1, 1, 1, 1, 3, 3, 3, 3, true},      // pads reach past the kernel
  };
  uint32_t seed = 100;
  for (const auto& k : cases) run_case(k, seed += 10);
}

TEST(ComputeConv, RandomShapes) {
  std::mt19937 rng(7);
  auto r = [&](int lo, int hi) { return static_cast<int64_t>(std::uniform_int_distribution<int>(lo, hi)(rng)); };
  for (int it = 0; it < 40; ++it) {
    ConvCase k{};
    k.group = r(1, 3);
    k.n = r(1, 2);
    k.c = k.group * r(1, 4);
    k.oc = k.group * r(1, 6);
    k.kh = r(1, 4);
    k.kw = r(1, 4);
    k.sh = r(1, 3);
    k.sw = r(1, 3);
    k.dh = r(1, 3);
    k.dw = r(1, 3);
    k.pt = r(0, 2);
    k.pl = r(0, 2);
    k.pb = r(0, 2);
    k.pr = r(0, 2);
    k.h = std::max<int64_t>(r(1, 14), (k.kh - 1) * k.dh + 1);
    k.w = std::max<int64_t>(r(1, 14), (k.kw - 1) * k.dw + 1);
    k.bias = r(0, 1) == 1;
    run_case(k, static_cast<uint32_t>(1000 + it));
  }
}

// SAME_UPPER puts the odd padding element at the end, SAME_LOWER at the start.
TEST(ComputeConv, AutoPadSame) {
  for (const char* mode : {"SAME_UPPER", "SAME_LOWER", "VALID"}) {
    const ConvCase base{1, 2, 7, 8, 3, 4, 3, 1, 2, 3, 1, 1, 0, 0, 0, 0, true};
    ConvCase k = base;
    const std::string m = mode;
    const int64_t in[2] = {k.h, k.w}, kk[2] = {k.kh, k.kw}, s[2] = {k.sh, k.sw};
    int64_t pb[2] = {0, 0}, pe[2] = {0, 0};
    if (m != "VALID") {
      for (int i = 0; i < 2; ++i) {
        const int64_t out = (in[i] + s[i] - 1) / s[i];
        const int64_t total = std::max<int64_t>(0, (out - 1) * s[i] + kk[i] - in[i]);
        pb[i] = m == "SAME_UPPER" ? total / 2 : total - total / 2;
        pe[i] = total - pb[i];
      }
    }
    k.pt = pb[0];
    k.pl = pb[1];
    k.pb = pe[0];
    k.pr = pe[1];
    const auto x = testing::random_floats(static_cast<size_t>(k.c * k.h * k.w), 5);
    const auto w = testing::random_floats(static_cast<size_t>(k.oc * k.c * k.kh * k.kw), 6);
    const auto b = testing::random_floats(static_cast<size_t>(k.oc), 7);
    OpTest t(OpType::kConv);
    t.input({1, k.c, k.h, k.w}, x).input({k.oc, k.c, k.kh, k.kw}, w, true).input({k.oc}, b, true);
    t.node().set_attr_string("auto_pad", mode);
    t.node().set_attr_ints("strides", {k.sh, k.sw});
    ASSERT_TRUE(t.run().ok()) << mode;
    const int64_t oh = (k.h + k.pt + k.pb - k.kh) / k.sh + 1, ow = (k.w + k.pl + k.pr - k.kw) / k.sw + 1;
    ASSERT_EQ(t.out_info().shape, (Shape{1, k.oc, oh, ow})) << mode;
    if (m != "VALID") {
      EXPECT_EQ(oh, (k.h + k.sh - 1) / k.sh);
      EXPECT_EQ(ow, (k.w + k.sw - 1) / k.sw);
    }
    testing::expect_near_all(t.out(), naive_conv(k, x, w, b, oh, ow));
  }
}

double apply_act(const std::string& act, double v) {
  if (act == "relu") return std::max(v, 0.0);
  if (act == "clip") return std::min(std::max(v, -0.25), 0.5);
  if (act == "hardswish") return v * std::min(std::max(v + 3.0, 0.0), 6.0) / 6.0;
  return v;
}

TEST(ComputeConv, FusedResidualAndActivation) {
  const ConvCase k{2, 4, 6, 5, 6, 3, 3, 2, 1, 1, 1, 1, 1, 1, 1, 1, true};
  const auto x = testing::random_floats(static_cast<size_t>(k.n * k.c * k.h * k.w), 11, -2.f, 2.f);
  const auto w = testing::random_floats(static_cast<size_t>(k.oc * 2 * 9), 12);
  const auto b = testing::random_floats(static_cast<size_t>(k.oc), 13);
  const auto res = testing::random_floats(static_cast<size_t>(k.n * k.oc * k.h * k.w), 14, -3.f, 3.f);
  const auto plain = naive_conv(k, x, w, b, k.h, k.w);
  for (const char* act : {"", "relu", "clip", "hardswish"}) {
    for (bool with_res : {false, true}) {
      OpTest t(OpType::kConv);
      t.input({k.n, k.c, k.h, k.w}, x).input({k.oc, 2, 3, 3}, w, true).input({k.oc}, b, true);
      if (with_res) t.input({k.n, k.oc, k.h, k.w}, res);
      t.node().set_attr_int("group", 2);
      t.node().set_attr_ints("pads", {1, 1, 1, 1});
      t.node().set_attr_string("activation", act);
      if (std::string(act) == "clip") {
        t.node().set_attr_float("clip_min", -0.25f);
        t.node().set_attr_float("clip_max", 0.5f);
      }
      ASSERT_TRUE(t.run(2).ok()) << act;
      std::vector<double> want(plain.size());
      for (size_t i = 0; i < want.size(); ++i) want[i] = apply_act(act, plain[i] + (with_res ? res[i] : 0.0));
      testing::expect_near_all(t.out(), want);
    }
  }
}

TEST(ComputeConv, AbsentBiasWithResidual) {
  const ConvCase k{1, 2, 4, 4, 2, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, false};
  const std::vector<float> x = testing::random_floats(32, 3), w = {1.f, 2.f, -1.f, 0.5f};
  const std::vector<float> res(32, 1.f);
  OpTest t(OpType::kConv);
  t.input({1, 2, 4, 4}, x).input({2, 2, 1, 1}, w, true).absent().input({1, 2, 4, 4}, res);
  ASSERT_TRUE(t.run().ok());
  auto want = naive_conv(k, x, w, {}, 4, 4);
  for (auto& v : want) v += 1.0;
  testing::expect_near_all(t.out(), want);
}

TEST(ComputeConv, Macs) {
  OpTest t(OpType::kConv);
  t.input_meta(DType::kFloat32, {2, 8, 10, 12}).input_meta(DType::kFloat32, {16, 4, 3, 3});
  t.node().set_attr_int("group", 2);
  t.node().set_attr_ints("pads", {1, 1, 1, 1});
  ASSERT_TRUE(t.infer().ok());
  EXPECT_EQ(t.macs(), uint64_t{2} * 16 * 10 * 12 * 4 * 9);
}

TEST(ComputeConv, Errors) {
  auto base = [] {
    OpTest t(OpType::kConv, "conv_bad");
    t.input_meta(DType::kFloat32, {1, 4, 5, 5}).input_meta(DType::kFloat32, {4, 4, 3, 3});
    return t;
  };
  {
    OpTest t = base();
    t.node().set_attr_ints("strides", {-1, 1});
    testing::expect_error(t.infer(), {"conv_bad", "strides", "-1"});
  }
  {
    OpTest t = base();
    t.node().set_attr_int("group", 3);
    testing::expect_error(t.infer(), {"conv_bad", "group", "3"});
  }
  {
    OpTest t = base();
    t.node().set_attr_int("group", 0);
    testing::expect_error(t.infer(), {"conv_bad", "group", "0"});
  }
  {
    OpTest t(OpType::kConv, "conv_big");
    t.input_meta(DType::kFloat32, {1, 4, 2, 5}).input_meta(DType::kFloat32, {4, 4, 3, 3});
    testing::expect_error(t.infer(), {"conv_big", "kernel", "larger than the padded input"});
  }
  {
    OpTest t = base();
    t.node().set_attr_float("alpha", 1.f);
    Status s = t.infer();
    testing::expect_error(s, {"conv_bad", "alpha"});
    EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  }
  {
    OpTest t = base();
    t.node().set_attr_string("activation", "swish");
    testing::expect_error(t.infer(), {"conv_bad", "activation", "swish"});
  }
  {
    OpTest t = base();
    t.node().set_attr_ints("pads", {1, 1, -1, 1});
    testing::expect_error(t.infer(), {"conv_bad", "pads", "-1"});
  }
  {
    OpTest t = base();
    t.node().set_attr_ints("dilations", {1, 1, 1});
    testing::expect_error(t.infer(), {"conv_bad", "dilations"});
  }
  {
    OpTest t = base();
    t.node().set_attr_string("auto_pad", "SAME");
    testing::expect_error(t.infer(), {"conv_bad", "auto_pad", "SAME"});
  }
  {
    OpTest t(OpType::kConv, "conv1d");
    t.input_meta(DType::kFloat32, {1, 4, 5}).input_meta(DType::kFloat32, {4, 4, 3});
    Status s = t.infer();
    testing::expect_error(s, {"conv1d", "2-D"});
    EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  }
  {
    OpTest t = base();
    t.input_meta(DType::kFloat32, {5});
    testing::expect_error(t.infer(), {"conv_bad", "bias", "5"});
  }
  {
    OpTest t = base();
    t.absent().input_meta(DType::kFloat32, {1, 4, 5, 5});
    testing::expect_error(t.infer(), {"conv_bad", "residual", "1x4x3x3"});
  }
  {
    OpTest t(OpType::kConv, "conv_i64");
    t.input_meta(DType::kInt64, {1, 4, 5, 5}).input_meta(DType::kFloat32, {4, 4, 3, 3});
    testing::expect_error(t.infer(), {"conv_i64", "int64"});
  }
  {
    OpTest t = base();
    t.node().set_attr_string("activation", "clip");
    t.node().set_attr_float("clip_min", 2.f);
    t.node().set_attr_float("clip_max", 1.f);
    testing::expect_error(t.infer(), {"conv_bad", "clip_min"});
  }
}

}  // namespace
}  // namespace synet
