// ResizeConv: the factorised kernel (common/resize_conv.h: GEMM on the small
// map, then sampling at the convolution's taps) against the reference that
// resizes and then convolves (ref/resize_conv_ref.h), through the op's
// create() for every kernel set, over random geometries: odd channel counts
// (tails of the GEMM panels and the 16-lane transpose), 1x1 to 6x7 maps,
// strides, dilations, asymmetric pads that reach past the resized map,
// nearest and bilinear with each coordinate mode, with and without a
// residual, batch 1 and 2. Plus the op's attribute checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "kernel_test_util.h"

namespace synet {
namespace {

using test::OpHarness;
using test::randv;

struct Geometry {
  int64_t batch = 1, c = 4, h = 2, w = 3, o = 5, kh = 3, kw = 3, rh = 12, rw = 16;
  int64_t stride = 1, dilation = 1, pad_t = 1, pad_l = 1, pad_b = 1, pad_r = 1;
  std::string mode = "linear", coord = "align_corners";
  bool residual = true;
};

OpHarness make(const Geometry& g, uint32_t seed) {
  std::mt19937 rng(seed);
  OpHarness h;
  h.node.name = "rc";
  h.node.op = OpType::kResizeConv;
  h.node.set_attr_string("mode", g.mode);
  h.node.set_attr_string("coordinate_transformation_mode", g.coord);
  h.node.set_attr_ints("resize_shape", {g.rh, g.rw});
  h.node.set_attr_floats("resize_scales", {static_cast<float>(g.rh) / static_cast<float>(g.h),
                                           static_cast<float>(g.rw) / static_cast<float>(g.w)});
  h.node.set_attr_ints("kernel_shape", {g.kh, g.kw});
  h.node.set_attr_ints("pads", {g.pad_t, g.pad_l, g.pad_b, g.pad_r});
  h.node.set_attr_ints("strides", {g.stride, g.stride});
  h.node.set_attr_ints("dilations", {g.dilation, g.dilation});
  h.add(Shape{g.batch, g.c, g.h, g.w}, randv(static_cast<size_t>(g.batch * g.c * g.h * g.w), rng), false);
  h.add(Shape{g.o, g.c, g.kh, g.kw}, randv(static_cast<size_t>(g.o * g.c * g.kh * g.kw), rng), true);
  if (g.residual) {
    const int64_t oh = (g.rh + g.pad_t + g.pad_b - g.dilation * (g.kh - 1) - 1) / g.stride + 1;
    const int64_t ow = (g.rw + g.pad_l + g.pad_r - g.dilation * (g.kw - 1) - 1) / g.stride + 1;
    h.add(Shape{g.batch, g.o, oh, ow}, randv(static_cast<size_t>(g.batch * g.o * oh * ow), rng), false);
  }
  return h;
}

float max_abs(const std::vector<float>& v) {
  float m = 0.f;
  for (float x : v) m = std::max(m, std::fabs(x));
  return m;
}

// The INT8 form: X uint8 (zero point zp), W int8, scale [O].
OpHarness make_u8(const Geometry& g, uint32_t seed, int32_t zp) {
  OpHarness h = make(g, seed);
  std::mt19937 rng(seed + 1000);
  std::uniform_int_distribution<int> u8(0, 255), s8(-127, 127);
  std::vector<uint8_t> x(static_cast<size_t>(g.batch * g.c * g.h * g.w));
  for (auto& v : x) v = static_cast<uint8_t>(u8(rng));
  std::vector<int8_t> w(static_cast<size_t>(g.o * g.c * g.kh * g.kw));
  for (auto& v : w) v = static_cast<int8_t>(s8(rng));
  std::vector<float> scale(static_cast<size_t>(g.o));
  for (auto& v : scale) v = std::uniform_real_distribution<float>(1e-4f, 2e-3f)(rng);
  OpHarness q;
  q.node = h.node;
  q.node.set_attr_int("x_zero_point", zp);
  q.add_bytes(Shape{g.batch, g.c, g.h, g.w}, DType::kUint8, x.data(), x.size(), false);
  q.add_bytes(Shape{g.o, g.c, g.kh, g.kw}, DType::kInt8, w.data(), w.size(), true);
  q.add(h.ins[2]->shape, h.data[2], false);  // g.residual must be set: scale is input 3
  q.add(Shape{g.o}, scale, true);
  return q;
}

class ResizeConvKernels : public ::testing::TestWithParam<IsaLevel> {};

void expect_matches_reference(const Geometry& g, uint32_t seed, IsaLevel isa, int threads) {
  OpHarness ref_h = make(g, seed);
  std::string ref_name, fast_name;
  const std::vector<float> ref = ref_h.run(IsaLevel::kScalar, 1, &ref_name);
  ASSERT_EQ(ref_name, "resize_conv_f32_ref");
  OpHarness fast_h = make(g, seed);
  const std::vector<float> fast = fast_h.run(isa, threads, &fast_name);
  ASSERT_EQ(fast_name, "resize_conv_f32");
  ASSERT_EQ(fast.size(), ref.size());
  // Sums of C·kh·kw products of values in [-1, 1], in another order: a
  // wrong tap, weight or sample is off by O(1) of the scale.
  const float tol = 2e-5f * (1.f + max_abs(ref));
  for (size_t i = 0; i < ref.size(); ++i)
    ASSERT_NEAR(fast[i], ref[i], tol) << "element " << i << " of " << ref.size() << ", seed " << seed;
}

TEST_P(ResizeConvKernels, PspBranchMatchesReference) {
  for (int64_t side : {1, 2, 3, 6}) {
    Geometry g;
    g.c = 37;
    g.o = 53;
    g.h = g.w = side;
    g.rh = 15;
    g.rw = 20;
    expect_matches_reference(g, static_cast<uint32_t>(side), GetParam(), 2);
  }
}

TEST_P(ResizeConvKernels, RandomGeometriesMatchReference) {
  const char* coords[] = {"half_pixel", "pytorch_half_pixel", "align_corners", "asymmetric", "tf_half_pixel_for_nn"};
  std::mt19937 rng(7);
  auto pick = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  for (uint32_t trial = 0; trial < 40; ++trial) {
    Geometry g;
    g.batch = pick(1, 2);
    g.c = pick(1, 40);
    g.o = pick(1, 37);
    g.h = pick(1, 6);
    g.w = pick(1, 7);
    g.rh = pick(g.h, 19);
    g.rw = pick(g.w, 23);
    g.kh = pick(0, 2) * 2 + 1;
    g.kw = pick(0, 1) * 2 + 1;
    g.stride = pick(1, 2);
    g.dilation = pick(1, 2);
    g.pad_t = pick(0, 3);
    g.pad_l = pick(0, 3);
    g.pad_b = pick(0, 3);
    g.pad_r = pick(0, 3);
    if (g.rh + g.pad_t + g.pad_b < g.dilation * (g.kh - 1) + 1) g.pad_b += g.dilation * (g.kh - 1);
    if (g.rw + g.pad_l + g.pad_r < g.dilation * (g.kw - 1) + 1) g.pad_r += g.dilation * (g.kw - 1);
    g.mode = pick(0, 2) == 0 ? "nearest" : "linear";
    g.coord = coords[pick(0, 4)];
    g.residual = pick(0, 1) == 1;
    SCOPED_TRACE(testing::Message() << "trial " << trial << ": " << g.batch << "x" << g.c << "x" << g.h << "x" << g.w
                                    << " -> " << g.rh << "x" << g.rw << ", " << g.o << " out, " << g.kh << "x" << g.kw
                                    << " s" << g.stride << " d" << g.dilation << ", " << g.mode << " " << g.coord
                                    << (g.residual ? ", residual" : ""));
    expect_matches_reference(g, 100 + trial, GetParam(), static_cast<int>(pick(1, 3)));
  }
}

TEST_P(ResizeConvKernels, ThreadCountDoesNotChangeTheResult) {
  Geometry g;
  g.c = 29;
  g.o = 41;
  g.h = 6;
  g.w = 5;
  g.rh = 30;
  g.rw = 40;
  std::string name;
  OpHarness a = make(g, 3), b = make(g, 3);
  const std::vector<float> one = a.run(GetParam(), 1, &name);
  const std::vector<float> three = b.run(GetParam(), 3, &name);
  ASSERT_EQ(one.size(), three.size());
  for (size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], three[i]) << i;
}

// The INT8 form against its reference (dequantized operands, then resize and
// convolve): the int32 sums are exact, so what differs is the float rounding
// of the scaling and the sampling.
TEST_P(ResizeConvKernels, Int8FormMatchesReference) {
  std::mt19937 rng(11);
  auto pick = [&](int64_t lo, int64_t hi) { return std::uniform_int_distribution<int64_t>(lo, hi)(rng); };
  for (uint32_t trial = 0; trial < 20; ++trial) {
    Geometry g;
    g.c = pick(1, 70);
    g.o = pick(1, 37);
    g.h = pick(1, 6);
    g.w = pick(1, 6);
    g.rh = pick(g.h, 17);
    g.rw = pick(g.w, 21);
    g.stride = pick(1, 2);
    g.dilation = pick(1, 2);
    g.pad_b = g.pad_r = g.dilation;
    g.pad_t = g.pad_l = g.dilation;
    g.mode = pick(0, 1) == 0 ? "nearest" : "linear";
    g.residual = true;
    const auto zp = static_cast<int32_t>(pick(0, 255));
    SCOPED_TRACE(testing::Message() << "trial " << trial << ", zp " << zp);
    std::string ref_name, fast_name;
    OpHarness a = make_u8(g, 200 + trial, zp), b = make_u8(g, 200 + trial, zp);
    const std::vector<float> ref = a.run(IsaLevel::kScalar, 1, &ref_name);
    const std::vector<float> fast = b.run(GetParam(), static_cast<int>(pick(1, 3)), &fast_name);
    ASSERT_EQ(ref_name, "resize_conv_u8_ref");
    ASSERT_EQ(fast_name, "resize_conv_u8");
    const float tol = 2e-5f * (1.f + max_abs(ref));
    for (size_t i = 0; i < ref.size(); ++i) ASSERT_NEAR(fast[i], ref[i], tol) << i;
  }
}

INSTANTIATE_TEST_SUITE_P(Isa, ResizeConvKernels, ::testing::ValuesIn(test::runnable_isas(false)),
                         [](const ::testing::TestParamInfo<IsaLevel>& p) { return std::string(isa_name(p.param)); });

// infer() must reject what the kernels cannot run, with the attribute named.
std::string infer_error(OpHarness& h) {
  std::vector<const TensorInfo*> in_ptrs;
  for (auto& t : h.ins) in_ptrs.push_back(t.get());
  TensorInfo* outs[] = {h.out.get()};
  h.node.inputs.assign(h.ins.size(), 0);
  h.node.outputs.assign(1, 0);
  NodeView v{h.node, in_ptrs, outs};
  const Status s = find_op_def(OpType::kResizeConv)->infer(v);
  return s.ok() ? "" : s.to_string();
}

TEST(ResizeConvOp, RejectsBadAttributesAndShapes) {
  {
    OpHarness h = make(Geometry{}, 1);
    EXPECT_EQ(infer_error(h), "");
  }
  {
    OpHarness h = make(Geometry{}, 1);
    h.node.set_attr_ints("resize_shape", {12});
    EXPECT_NE(infer_error(h).find("resize_shape"), std::string::npos);
  }
  {
    OpHarness h = make(Geometry{}, 1);
    h.node.set_attr_floats("resize_scales", {1.f, -2.f});
    EXPECT_NE(infer_error(h).find("resize_scales"), std::string::npos);
  }
  {
    OpHarness h = make(Geometry{}, 1);
    h.node.set_attr_string("mode", "cubic");
    EXPECT_NE(infer_error(h).find("cubic"), std::string::npos);
  }
  {
    OpHarness h = make(Geometry{}, 1);
    h.ins[2]->shape = Shape{1, 5, 12, 15};  // the output is 12 x 16
    EXPECT_NE(infer_error(h).find("residual"), std::string::npos);
  }
  {
    OpHarness h = make(Geometry{}, 1);
    h.ins[1]->shape = Shape{5, 3, 3, 3};  // W's channels must be X's
    EXPECT_NE(infer_error(h).find("weight W"), std::string::npos);
  }
}

}  // namespace
}  // namespace synet
