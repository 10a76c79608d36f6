// QuantizeLinear / DequantizeLinear against values worked out from the ONNX
// definition, and the QConv op: bit-exact against the reference INT8
// convolution (kernels/ref/qconv_ref.h) through the op's own attribute
// parsing, and, dequantised, within one quantization step of FP32 conv.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "ref/conv_ref.h"
#include "ref/qconv_ref.h"
#include "tensor_test_util.h"

namespace synet {
namespace {

using testing::expect_error;
using testing::OpHarness;

TEST(QuantizeLinear, RoundsHalfToEvenAddsZeroPointAndSaturates) {
  // x / 0.5 = -2, 0, 0.52, 0.5, 600, NaN -> round -2, 0, 1, 0 (tie: even), 600 -> + 10, saturated.
  OpHarness h(OpType::kQuantizeLinear);
  h.input<float>({6}, {-1.f, 0.f, 0.26f, 0.25f, 300.f, NAN})
      .constant<float>({}, {0.5f})
      .constant<uint8_t>({}, {10});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().dtype, DType::kUint8);
  EXPECT_EQ(h.out<uint8_t>(), (std::vector<uint8_t>{8, 10, 11, 10, 255, 10}));

  OpHarness s(OpType::kQuantizeLinear);  // int8 zero point -3: the int8 type
  s.input<float>({4}, {-1.f, 0.75f, 300.f, -300.f}).constant<float>({}, {0.5f}).constant<int8_t>({}, {-3});
  ASSERT_TRUE(s.run().ok());
  EXPECT_EQ(s.out_info().dtype, DType::kInt8);
  EXPECT_EQ(s.out<int8_t>(), (std::vector<int8_t>{-5, -1, 127, -128}));  // 1.5 -> 2 (even)

  OpHarness d(OpType::kQuantizeLinear);  // no zero point: uint8, zero point 0
  d.input<float>({2}, {-1.f, 1.f}).constant<float>({}, {0.25f});
  ASSERT_TRUE(d.run().ok());
  EXPECT_EQ(d.out<uint8_t>(), (std::vector<uint8_t>{0, 4}));
}

TEST(DequantizeLinear, SubtractsZeroPointAndScales) {
  OpHarness h(OpType::kDequantizeLinear);
  h.input<uint8_t>({3}, {0, 10, 255}).constant<float>({}, {0.5f}).constant<uint8_t>({}, {10});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out<float>(), (std::vector<float>{-5.f, 0.f, 122.5f}));
  OpHarness s(OpType::kDequantizeLinear);
  s.input<int8_t>({2}, {-128, 127}).constant<float>({}, {2.f}).constant<int8_t>({}, {1});
  ASSERT_TRUE(s.run().ok());
  EXPECT_EQ(s.out<float>(), (std::vector<float>{-258.f, 252.f}));
}

TEST(QuantizeLinear, RefusesWhatItCannotRunWithAReason) {
  {
    OpHarness h(OpType::kQuantizeLinear);  // per-axis scale
    h.input<float>({2, 2}, {1, 2, 3, 4}).constant<float>({2}, {0.5f, 1.f});
    expect_error(h.infer(), StatusCode::kUnsupported, {"per-tensor"});
  }
  {
    OpHarness h(OpType::kQuantizeLinear);  // scale 0
    h.input<float>({1}, {1}).constant<float>({}, {0.f});
    expect_error(h.infer(), StatusCode::kInvalidModel, {"scale = 0"});
  }
  {
    OpHarness h(OpType::kQuantizeLinear);  // scale computed at run time
    h.input<float>({1}, {1}).input<float>({}, {0.5f});
    expect_error(h.infer(), StatusCode::kUnsupported, {"must be a constant"});
  }
  {
    OpHarness h(OpType::kDequantizeLinear);  // x uint8, zero point int8
    h.input<uint8_t>({1}, {1}).constant<float>({}, {0.5f}).constant<int8_t>({}, {0});
    expect_error(h.infer(), StatusCode::kInvalidModel, {"must match"});
  }
}

struct QConvCase {
  int64_t n, c, h, w, oc, k, stride, pad, dilation, group;
  bool bias, residual, relu;
};

TEST(QConv, EqualsTheReferenceAndTracksFp32) {
  std::mt19937 rng(7);
  const QConvCase cases[] = {
      {1, 8, 9, 11, 16, 3, 1, 1, 1, 1, true, false, true},  {1, 16, 7, 7, 24, 1, 1, 0, 1, 1, false, true, false},
      {2, 6, 10, 9, 6, 3, 2, 1, 1, 6, true, false, false}, {1, 12, 13, 12, 20, 3, 1, 2, 2, 1, true, true, true},
      {1, 3, 17, 15, 5, 7, 2, 3, 1, 1, true, false, true},
  };
  for (const QConvCase& t : cases) {
    SCOPED_TRACE(::testing::Message() << "c=" << t.c << " oc=" << t.oc << " k=" << t.k << " s=" << t.stride
                                    << " d=" << t.dilation << " g=" << t.group);
    ConvParams p;
    p.batch = t.n, p.in_c = t.c, p.in_h = t.h, p.in_w = t.w, p.out_c = t.oc, p.group = t.group;
    p.kernel_h = p.kernel_w = t.k, p.stride_h = p.stride_w = t.stride, p.dilation_h = p.dilation_w = t.dilation;
    p.pad_top = p.pad_left = t.pad;
    p.out_h = (t.h + 2 * t.pad - t.dilation * (t.k - 1) - 1) / t.stride + 1;
    p.out_w = (t.w + 2 * t.pad - t.dilation * (t.k - 1) - 1) / t.stride + 1;
    const int64_t cg = t.c / t.group, nx = t.n * t.c * t.h * t.w, nw = t.oc * cg * t.k * t.k;
    const int64_t ny = t.n * t.oc * p.out_h * p.out_w;
    std::uniform_int_distribution<int> u8(0, 255), s8(-127, 127);
    std::uniform_real_distribution<float> sc(0.002f, 0.02f), bi(-20.f, 20.f);
    std::vector<uint8_t> x(static_cast<size_t>(nx)), r(static_cast<size_t>(ny));
    std::vector<int8_t> w(static_cast<size_t>(nw));
    std::vector<float> scale(static_cast<size_t>(t.oc)), bias(static_cast<size_t>(t.oc));
    for (auto& v : x) v = static_cast<uint8_t>(u8(rng));
    for (auto& v : r) v = static_cast<uint8_t>(u8(rng));
    for (auto& v : w) v = static_cast<int8_t>(s8(rng));
    for (auto& v : scale) v = sc(rng);
    for (auto& v : bias) v = bi(rng);
    const int32_t x_zp = 117, y_zp = 90, r_zp = 130;
    const float r_scale = 0.7f;

    OpHarness h(OpType::kQConv);
    h.node.set_attr_ints("strides", {t.stride, t.stride});
    h.node.set_attr_ints("pads", {t.pad, t.pad, t.pad, t.pad});
    h.node.set_attr_ints("dilations", {t.dilation, t.dilation});
    h.node.set_attr_int("group", t.group);
    h.node.set_attr_int("x_zero_point", x_zp);
    h.node.set_attr_int("y_zero_point", y_zp);
    if (t.relu) h.node.set_attr_int("y_min", y_zp);
    h.input<uint8_t>({t.n, t.c, t.h, t.w}, x).constant<int8_t>({t.oc, cg, t.k, t.k}, w).constant<float>({t.oc}, scale);
    if (t.bias)
      h.constant<float>({t.oc}, bias);
    else
      h.absent();
    if (t.residual) {
      h.input<uint8_t>({t.n, t.oc, p.out_h, p.out_w}, r);
      h.node.set_attr_int("residual_zero_point", r_zp);
      h.node.set_attr_float("residual_scale", r_scale);
    }
    ASSERT_TRUE(h.run().ok()) << h.run().to_string();
    ASSERT_EQ(h.out_info().dtype, DType::kUint8);
    const std::vector<uint8_t> got = h.out<uint8_t>();

    QgemmEpilogue ep;
    std::vector<uint8_t> want(static_cast<size_t>(ny));
    ep.c = want.data();
    ep.ldc = p.out_h * p.out_w;
    ep.scale = scale.data();
    ep.bias = t.bias ? bias.data() : nullptr;
    ep.out_zp = y_zp;
    ep.out_min = t.relu ? y_zp : 0;
    if (t.residual) ep.residual = r.data(), ep.ld_residual = ep.ldc, ep.res_zp = r_zp, ep.res_scale = r_scale;
    qconv2d_ref(p, x.data(), x_zp, w.data(), ep);
    EXPECT_EQ(got, want);

    // The same convolution in FP32 on the dequantised values (x_scale 1, so
    // the output scale is `scale`): within half a step plus float noise.
    std::vector<float> xf(x.size()), wf(w.size()), yf(static_cast<size_t>(ny));
    for (size_t i = 0; i < x.size(); ++i) xf[i] = static_cast<float>(int(x[i]) - x_zp);
    for (size_t i = 0; i < w.size(); ++i) wf[i] = w[i];
    ConvParams pf = p;
    pf.activation = ConvActivation::kNone;
    conv2d_f32_ref(pf, xf.data(), wf.data(), nullptr, nullptr, yf.data(), nullptr);
    const int64_t plane = p.out_h * p.out_w;
    for (int64_t i = 0; i < ny; ++i) {
      const int64_t m = (i / plane) % t.oc;
      float v = yf[static_cast<size_t>(i)] * scale[static_cast<size_t>(m)] + (t.bias ? bias[static_cast<size_t>(m)] : 0.f);
      if (t.residual) v += (int(r[static_cast<size_t>(i)]) - r_zp) * r_scale;
      v = std::clamp(v + y_zp, t.relu ? float(y_zp) : 0.f, 255.f);
      ASSERT_NEAR(got[static_cast<size_t>(i)], v, 0.5f + 1e-3f * std::fabs(v)) << "at " << i;
    }
  }
}

TEST(QConv, FloatOutputAndBadAttributes) {
  // 1x1, one channel in and out: y = (x - 3) * 2 * 0.5 + 1, ReLU.
  OpHarness h(OpType::kQConv);
  h.node.set_attr_int("x_zero_point", 3);
  h.node.set_attr_string("output", "float32");
  h.node.set_attr_int("relu", 1);
  h.input<uint8_t>({1, 1, 1, 3}, {0, 3, 10}).constant<int8_t>({1, 1, 1, 1}, {2}).constant<float>({1}, {0.5f});
  h.constant<float>({1}, {1.f});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().dtype, DType::kFloat32);
  EXPECT_EQ(h.out<float>(), (std::vector<float>{0.f, 1.f, 8.f}));  // -2 -> ReLU 0

  OpHarness b(OpType::kQConv);
  b.node.set_attr_int("y_zero_point", 300);
  b.input<uint8_t>({1, 1, 1, 1}, {0}).constant<int8_t>({1, 1, 1, 1}, {1}).constant<float>({1}, {1.f});
  expect_error(b.infer(), StatusCode::kInvalidModel, {"y_zero_point", "300"});
  OpHarness f(OpType::kQConv);  // float activations are not QConv's
  f.input<float>({1, 1, 1, 1}, {0}).constant<int8_t>({1, 1, 1, 1}, {1}).constant<float>({1}, {1.f});
  expect_error(f.infer(), StatusCode::kUnsupported, {"uint8"});
}

}  // namespace
}  // namespace synet
