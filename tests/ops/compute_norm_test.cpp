// Softmax, LayerNormalization, BatchNormalization and Gelu.
#include <gtest/gtest.h>

#include <cmath>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

TEST(ComputeSoftmax, Opset13AlongEachAxis) {
  const Shape s{2, 3, 4};
  const auto x = testing::random_floats(24, 5, -3.f, 3.f);
  for (int64_t axis : {0, 1, 2, -1, -2}) {
    SCOPED_TRACE(axis);
    const int ax = static_cast<int>(axis < 0 ? axis + 3 : axis);
    int64_t outer = 1, inner = 1;
    for (int d = 0; d < ax; ++d) outer *= s[d];
    for (int d = ax + 1; d < 3; ++d) inner *= s[d];
    const int64_t dim = s[ax];
    std::vector<double> want(24);
    for (int64_t o = 0; o < outer; ++o)
      for (int64_t i = 0; i < inner; ++i) {
        double sum = 0;
        for (int64_t d = 0; d < dim; ++d) sum += std::exp(static_cast<double>(x[static_cast<size_t>((o * dim + d) * inner + i)]));
        for (int64_t d = 0; d < dim; ++d) {
          const auto idx = static_cast<size_t>((o * dim + d) * inner + i);
          want[idx] = std::exp(static_cast<double>(x[idx])) / sum;
        }
      }
    std::vector<float> y1;
    for (int threads : {1, 3}) {
      OpTest t(OpType::kSoftmax);
      t.input(s, x);
      t.node().set_attr_int("axis", axis);
      ASSERT_TRUE(t.run(threads).ok());
      testing::expect_near_all(t.out(), want);
      if (threads == 1) y1 = t.out();
      else testing::expect_bit_identical(y1, t.out());
    }
  }
}

TEST(ComputeSoftmax, DefaultAxisAndLegacyFlatten) {
  const std::vector<float> x = {1, 2, 3, 4, 5, 6};  // 1x2x3
  OpTest d(OpType::kSoftmax);
  d.input({1, 2, 3}, x);
  ASSERT_TRUE(d.run().ok());
  const double e1 = std::exp(1.0), e2 = std::exp(2.0), e3 = std::exp(3.0), s = e1 + e2 + e3;
  testing::expect_near_all(d.out(), {e1 / s, e2 / s, e3 / s, e1 / s, e2 / s, e3 / s});
  // Legacy: default axis 1 flattens [2,3] into one block of 6.
  OpTest l(OpType::kSoftmax);
  l.input({1, 2, 3}, x);
  l.node().set_attr_int("legacy_axis_flatten", 1);
  ASSERT_TRUE(l.run().ok());
  double tot = 0;
  for (int i = 1; i <= 6; ++i) tot += std::exp(static_cast<double>(i));
  std::vector<double> want;
  for (int i = 1; i <= 6; ++i) want.push_back(std::exp(static_cast<double>(i)) / tot);
  testing::expect_near_all(l.out(), want);
}

TEST(ComputeSoftmax, StableForLargeInputs) {
  OpTest t(OpType::kSoftmax);
  t.input({3}, {1000.f, 1000.f, -1000.f});
  ASSERT_TRUE(t.run().ok());
  testing::expect_near_all(t.out(), {0.5, 0.5, 0.0});
}

TEST(ComputeSoftmax, Errors) {
  OpTest t(OpType::kSoftmax, "sm");
  t.input_meta(DType::kFloat32, {2, 3});
  t.node().set_attr_int("axis", 2);
  testing::expect_error(t.infer(), {"sm", "axis", "2"});
}

TEST(ComputeLayerNorm, AxesScaleBias) {
  const Shape s{2, 3, 8};
  const auto x = testing::random_floats(48, 8, -2.f, 5.f);
  for (int64_t axis : {-1, 1, 2}) {
    SCOPED_TRACE(axis);
    const int ax = static_cast<int>(axis < 0 ? axis + 3 : axis);
    int64_t rows = 1, norm = 1;
    for (int d = 0; d < ax; ++d) rows *= s[d];
    for (int d = ax; d < 3; ++d) norm *= s[d];
    Shape ps;
    for (int d = ax; d < 3; ++d) ps[ps.rank++] = s[d];
    const auto scale = testing::random_floats(static_cast<size_t>(norm), 9);
    const auto bias = testing::random_floats(static_cast<size_t>(norm), 10);
    for (bool with_bias : {false, true}) {
      OpTest t(OpType::kLayerNormalization);
      t.input(s, x).input(ps, scale, true);
      if (with_bias) t.input(ps, bias, true);
      t.node().set_attr_int("axis", axis);
      t.node().set_attr_float("epsilon", 1e-3f);
      ASSERT_TRUE(t.run(2).ok()) << t.infer().to_string();
      std::vector<double> want;
      for (int64_t r = 0; r < rows; ++r) {
        double mean = 0, var = 0;
        for (int64_t i = 0; i < norm; ++i) mean += x[static_cast<size_t>(r * norm + i)];
        mean /= static_cast<double>(norm);
        for (int64_t i = 0; i < norm; ++i) var += std::pow(x[static_cast<size_t>(r * norm + i)] - mean, 2);
        var /= static_cast<double>(norm);
        for (int64_t i = 0; i < norm; ++i)
          want.push_back((x[static_cast<size_t>(r * norm + i)] - mean) / std::sqrt(var + 1e-3) * scale[static_cast<size_t>(i)] +
                         (with_bias ? bias[static_cast<size_t>(i)] : 0.0));
      }
      testing::expect_near_all(t.out(), want, 1e-4, 1e-4);
    }
  }
}

TEST(ComputeLayerNorm, Errors) {
  OpTest t(OpType::kLayerNormalization, "ln");
  t.input_meta(DType::kFloat32, {2, 8}).input_meta(DType::kFloat32, {8});
  t.outputs(2);
  testing::expect_error(t.infer(), {"ln", "Mean"});
  OpTest s(OpType::kLayerNormalization, "ln");
  s.input_meta(DType::kFloat32, {2, 8}).input_meta(DType::kFloat32, {4});
  testing::expect_error(s.infer(), {"ln", "Scale", "4"});
  OpTest a(OpType::kLayerNormalization, "ln");
  a.input_meta(DType::kFloat32, {2, 8}).input_meta(DType::kFloat32, {8});
  a.node().set_attr_int("axis", -3);
  testing::expect_error(a.infer(), {"ln", "axis", "-3"});
}

TEST(ComputeBatchNorm, MatchesFormula) {
  const Shape s{2, 3, 2, 2};
  const auto x = testing::random_floats(24, 1);
  const std::vector<float> scale = {1.f, 2.f, -0.5f}, b = {0.f, 1.f, 2.f}, mean = {0.1f, -0.2f, 0.3f},
                           var = {1.f, 0.25f, 4.f};
  OpTest t(OpType::kBatchNormalization);
  t.input(s, x).input({3}, scale, true).input({3}, b, true).input({3}, mean, true).input({3}, var, true);
  t.node().set_attr_float("epsilon", 1e-2f);
  t.node().set_attr_float("momentum", 0.9f);
  ASSERT_TRUE(t.run(3).ok());
  std::vector<double> want;
  for (int n = 0; n < 2; ++n)
    for (size_t c = 0; c < 3; ++c)
      for (int i = 0; i < 4; ++i)
        want.push_back((x[static_cast<size_t>((n * 3 + static_cast<int>(c)) * 4 + i)] - mean[c]) / std::sqrt(var[c] + 1e-2) * scale[c] + b[c]);
  testing::expect_near_all(t.out(), want);
}

TEST(ComputeBatchNorm, Errors) {
  OpTest t(OpType::kBatchNormalization, "bn");
  t.input_meta(DType::kFloat32, {1, 3, 2, 2});
  for (int i = 0; i < 3; ++i) t.input_meta(DType::kFloat32, {3});
  t.input_meta(DType::kFloat32, {4});
  testing::expect_error(t.infer(), {"bn", "input_var", "4"});
  OpTest m(OpType::kBatchNormalization, "bn");
  m.input_meta(DType::kFloat32, {1, 3, 2, 2});
  for (int i = 0; i < 4; ++i) m.input_meta(DType::kFloat32, {3});
  m.node().set_attr_int("training_mode", 1);
  testing::expect_error(m.infer(), {"bn", "training_mode"});
}

TEST(ComputeGelu, ExactErfForm) {
  const std::vector<float> x = {-3.f, -1.f, -0.5f, 0.f, 0.5f, 1.f, 2.f, 10.f};
  OpTest t(OpType::kGelu);
  t.input({2, 4}, x);
  ASSERT_TRUE(t.run().ok());
  std::vector<double> want;
  for (float v : x) want.push_back(0.5 * v * (1.0 + std::erf(v / std::sqrt(2.0))));
  testing::expect_near_all(t.out(), want);
  EXPECT_NEAR(t.out()[5], 0.8413447, 1e-6);
  OpTest a(OpType::kGelu, "gelu");
  a.input({1}, {1.f});
  a.node().set_attr_string("approximate", "tanh");
  testing::expect_error(a.infer(), {"gelu", "approximate", "tanh"});
}

}  // namespace
}  // namespace synet
