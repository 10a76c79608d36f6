#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

const std::vector<float> kImg = {1, 2, 4, 3, 5, 9};  // 1x1x2x3

OpTest resize_op(const Shape& xs, const std::vector<float>& x, const std::string& mode, const std::string& coord,
                 const std::vector<float>& scales, const std::vector<int64_t>& sizes,
                 const std::string& nearest = "round_prefer_floor") {
  OpTest t(OpType::kResize, "resize");
  t.input(xs, x).absent();
  if (!scales.empty())
    t.input({static_cast<int64_t>(scales.size())}, scales, true);
  else
    t.input({0}, {}, true);  // opset-11 style: empty scales next to sizes
  if (!sizes.empty()) t.input_i64({static_cast<int64_t>(sizes.size())}, sizes);
  t.node().set_attr_string("mode", mode);
  t.node().set_attr_string("coordinate_transformation_mode", coord);
  t.node().set_attr_string("nearest_mode", nearest);
  return t;
}

// Expected values computed with torch.nn.functional.interpolate.
TEST(ComputeResize, HandValuesFromPyTorch) {
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "pytorch_half_pixel", {1, 1, 2, 2}, {});
    ASSERT_TRUE(t.run().ok());
    EXPECT_EQ(t.out_info().shape, (Shape{1, 1, 4, 6}));
    testing::expect_near_all(t.out(), {1.0, 1.25, 1.75, 2.5,    3.5,   4.0,  1.5, 1.8125, 2.4375, 3.375, 4.625, 5.25,
                                       2.5, 2.9375, 3.8125, 5.125, 6.875, 7.75, 3.0, 3.5,    4.5,    6.0,   8.0,   9.0});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "align_corners", {}, {1, 1, 3, 4});
    ASSERT_TRUE(t.run().ok());
    testing::expect_near_all(t.out(), {1, 5.0 / 3, 8.0 / 3, 4, 2, 3, 4.5, 6.5, 3, 13.0 / 3, 19.0 / 3, 9});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "nearest", "asymmetric", {1, 1, 2, 2}, {}, "floor");
    ASSERT_TRUE(t.run().ok());
    testing::expect_near_all(t.out(), {1, 1, 2, 2, 4, 4, 1, 1, 2, 2, 4, 4, 3, 3, 5, 5, 9, 9, 3, 3, 5, 5, 9, 9});
  }
}

// Straight reimplementation of the ONNX Resize formulas for one axis.
double src_coord(const std::string& coord, int64_t x, int64_t in, int64_t out, double scale) {
  if (coord == "half_pixel") return (x + 0.5) / scale - 0.5;
  if (coord == "pytorch_half_pixel") return out > 1 ? (x + 0.5) / scale - 0.5 : 0.0;
  // ONNX: length_resized = in * scale (unrounded when scales are given).
  if (coord == "align_corners") {
    (void)out;
    const double len = static_cast<double>(in) * scale;
    return len <= 1.0 ? 0.0 : x * static_cast<double>(in - 1) / (len - 1.0);
  }
  return x / scale;  // asymmetric
}

int64_t nearest_pick(const std::string& mode, double c, int64_t in) {
  int64_t i;
  const double fl = std::floor(c);
  if (mode == "floor") i = static_cast<int64_t>(fl);
  else if (mode == "ceil") i = static_cast<int64_t>(std::ceil(c));
  else if (c - fl == 0.5) i = static_cast<int64_t>(mode == "round_prefer_floor" ? fl : fl + 1);
  else i = static_cast<int64_t>(std::floor(c + 0.5));
  return std::min<int64_t>(std::max<int64_t>(i, 0), in - 1);
}

std::vector<double> naive_resize(const std::vector<float>& x, int64_t planes, int64_t ih, int64_t iw, int64_t oh,
                                 int64_t ow, double sh, double sw, const std::string& mode, const std::string& coord,
                                 const std::string& nearest) {
  std::vector<double> y;
  auto at = [&](int64_t p, int64_t h, int64_t w) {
    h = std::min<int64_t>(std::max<int64_t>(h, 0), ih - 1);
    w = std::min<int64_t>(std::max<int64_t>(w, 0), iw - 1);
    return static_cast<double>(x[static_cast<size_t>((p * ih + h) * iw + w)]);
  };
  for (int64_t p = 0; p < planes; ++p)
    for (int64_t h = 0; h < oh; ++h)
      for (int64_t w = 0; w < ow; ++w) {
        const double ch = src_coord(coord, h, ih, oh, sh), cw = src_coord(coord, w, iw, ow, sw);
        if (mode == "nearest") {
          y.push_back(at(p, nearest_pick(nearest, ch, ih), nearest_pick(nearest, cw, iw)));
        } else {
          const auto h0 = static_cast<int64_t>(std::floor(ch)), w0 = static_cast<int64_t>(std::floor(cw));
          const double lh = ch - h0, lw = cw - w0;
          y.push_back((1 - lh) * ((1 - lw) * at(p, h0, w0) + lw * at(p, h0, w0 + 1)) +
                      lh * ((1 - lw) * at(p, h0 + 1, w0) + lw * at(p, h0 + 1, w0 + 1)));
        }
      }
  return y;
}

TEST(ComputeResize, EveryModeAgainstFormulas) {
  struct Geo {
    int64_t ih, iw;
    float sh, sw;       // used when sizes are empty
    int64_t oh, ow;     // used when > 0 (sizes)
  };
  const Geo geos[] = {{4, 5, 2.f, 2.f, 0, 0},  {5, 3, 0.5f, 1.5f, 0, 0}, {3, 4, 3.f, 0.75f, 0, 0},
                      {7, 6, 0, 0, 3, 11},      {2, 2, 0, 0, 1, 1},        {1, 5, 0, 0, 4, 2}};
  const auto x = testing::random_floats(2 * 3 * 7 * 6, 77);
  int count = 0;
  for (const char* mode : {"nearest", "linear"})
    for (const char* coord : {"half_pixel", "pytorch_half_pixel", "align_corners", "asymmetric"})
      for (const char* nearest : {"round_prefer_floor", "round_prefer_ceil", "floor", "ceil"}) {
        if (std::string(mode) == "linear" && std::string(nearest) != "round_prefer_floor") continue;
        for (const Geo& g : geos) {
          SCOPED_TRACE(::testing::Message() << mode << " " << coord << " " << nearest << " in " << g.ih << "x" << g.iw
                                            << " case " << count++);
          std::vector<float> xi(x.begin(), x.begin() + 2 * 3 * g.ih * g.iw);
          const bool by_size = g.oh > 0;
          OpTest t = by_size ? resize_op({2, 3, g.ih, g.iw}, xi, mode, coord, {}, {2, 3, g.oh, g.ow}, nearest)
                             : resize_op({2, 3, g.ih, g.iw}, xi, mode, coord, {1, 1, g.sh, g.sw}, {}, nearest);
          ASSERT_TRUE(t.run(3).ok()) << t.infer().to_string();
          const int64_t oh = by_size ? g.oh : static_cast<int64_t>(std::floor(g.ih * static_cast<double>(g.sh)));
          const int64_t ow = by_size ? g.ow : static_cast<int64_t>(std::floor(g.iw * static_cast<double>(g.sw)));
          ASSERT_EQ(t.out_info().shape, (Shape{2, 3, oh, ow}));
          const double sh = by_size ? static_cast<double>(oh) / g.ih : g.sh;
          const double sw = by_size ? static_cast<double>(ow) / g.iw : g.sw;
          testing::expect_near_all(t.out(), naive_resize(xi, 6, g.ih, g.iw, oh, ow, sh, sw, mode, coord, nearest));
        }
      }
}

// Ties: asymmetric 0.5 scale samples exactly at x.5 for round_* modes.
TEST(ComputeResize, NearestTieBreaking) {
  const std::vector<float> x = {10, 20, 30, 40};  // 1x1x1x4
  // out 3 from 4 via sizes, align_corners: coords 0, 1.5, 3.
  OpTest f = resize_op({1, 1, 1, 4}, x, "nearest", "align_corners", {}, {1, 1, 1, 3}, "round_prefer_floor");
  ASSERT_TRUE(f.run().ok());
  testing::expect_near_all(f.out(), {10, 20, 40});
  OpTest c = resize_op({1, 1, 1, 4}, x, "nearest", "align_corners", {}, {1, 1, 1, 3}, "round_prefer_ceil");
  ASSERT_TRUE(c.run().ok());
  testing::expect_near_all(c.out(), {10, 30, 40});
}

TEST(ComputeResize, Errors) {
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "cubic", "half_pixel", {1, 1, 2, 2}, {});
    Status s = t.infer();
    testing::expect_error(s, {"resize", "cubic"});
    EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "tf_crop_and_resize", {1, 1, 2, 2}, {});
    testing::expect_error(t.infer(), {"resize", "tf_crop_and_resize"});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "half_pixel", {1, 2, 2, 2}, {});
    testing::expect_error(t.infer(), {"resize", "scales", "channel"});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "half_pixel", {1, 1, -2, 2}, {});
    testing::expect_error(t.infer(), {"resize", "scales", "-2"});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "linear", "half_pixel", {1, 1, 0.1f, 1}, {});
    testing::expect_error(t.infer(), {"resize", "empty"});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "bicubic", "half_pixel", {1, 1, 2, 2}, {});
    testing::expect_error(t.infer(), {"resize", "mode", "bicubic"});
  }
  {
    OpTest t = resize_op({1, 1, 2, 3}, kImg, "nearest", "half_pixel", {1, 1, 2, 2}, {}, "round");
    testing::expect_error(t.infer(), {"resize", "nearest_mode", "round"});
  }
  {
    // Scales must be a constant.
    OpTest t(OpType::kResize, "resize");
    t.input({1, 1, 2, 3}, kImg).absent().input({4}, {1, 1, 2, 2}, false);
    testing::expect_error(t.infer(), {"resize", "scales", "constant"});
  }
  {
    OpTest t(OpType::kResize, "resize");
    t.input({1, 1, 2, 3}, kImg).absent().input({4}, {1, 1, 2, 2}, true);
    t.node().set_attr_int("keep_aspect_ratio_policy", 1);
    testing::expect_error(t.infer(), {"resize", "keep_aspect_ratio_policy"});
  }
  {
    OpTest t(OpType::kResize, "resize");
    t.input({2, 3}, {1, 2, 3, 4, 5, 6}).absent().input({2}, {2, 2}, true);
    testing::expect_error(t.infer(), {"resize", "4-D"});
  }
}

}  // namespace
}  // namespace synet
