// Softmax over the last axis: each optimized kernel set against the
// reference, over row lengths with every vector tail (1, 15, 17, 33, 197 ...).
// Tolerance: relative 2e-6 (vexp is ~2 ulp, the denominator is summed in
// another order), absolute 1e-30 for the far tail, where vexp's clamp gives
// ~1e-38 instead of 0. One vs three threads must be bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vecops_test_util.h"

namespace synet::test {
namespace {

class SoftmaxVec : public VecIsaTest {};

std::vector<float> run_softmax(const Shape& s, const std::vector<float>& x, int64_t axis, IsaLevel isa, int threads,
                               std::string* name = nullptr) {
  VecOpRun r(OpType::kSoftmax);
  r.input(s, x);
  r.node().set_attr_int("axis", axis);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

TEST_P(SoftmaxVec, RowLengthsWithTailsMatchReference) {
  std::mt19937 rng(7);
  for (int64_t dim : {1, 2, 15, 16, 17, 31, 33, 64, 100, 197, 768, 1000}) {
    for (int64_t rows : {1, 3, 64}) {
      const Shape s{rows, dim};
      auto x = randv(static_cast<size_t>(rows * dim), rng, -12.f, 12.f);
      std::string name;
      const auto want = run_softmax(s, x, -1, IsaLevel::kScalar, 1);
      const auto got = run_softmax(s, x, -1, GetParam(), 1, &name);
      EXPECT_EQ(name, std::string("softmax_f32__") + isa_name(GetParam()));
      const std::string what = "rows " + std::to_string(rows) + " dim " + std::to_string(dim);
      expect_close(got, want, 2e-6, 1e-30, what);
      expect_bitwise(run_softmax(s, x, -1, GetParam(), 3), got, what);
    }
  }
}

TEST_P(SoftmaxVec, VitAttentionShape) {
  std::mt19937 rng(8);
  const Shape s{1, 12, 197, 197};
  auto x = randv(static_cast<size_t>(s.numel()), rng, -8.f, 8.f);
  const auto want = run_softmax(s, x, 3, IsaLevel::kScalar, 2);
  const auto got = run_softmax(s, x, 3, GetParam(), 2);
  expect_close(got, want, 2e-6, 1e-30, "vit");
  expect_bitwise(run_softmax(s, x, 3, GetParam(), 1), got, "vit 1 thread");
}

TEST_P(SoftmaxVec, HugeLogitsNegInfAndNaN) {
  // Large offsets must not overflow; -inf gives (almost) 0; a NaN makes its row NaN.
  const int64_t dim = 37;
  std::vector<float> x(static_cast<size_t>(3 * dim));
  for (int64_t i = 0; i < dim; ++i) {
    x[static_cast<size_t>(i)] = 1000.f + static_cast<float>(i);
    x[static_cast<size_t>(dim + i)] = i % 3 == 0 ? -INFINITY : -0.5f * static_cast<float>(i);
    x[static_cast<size_t>(2 * dim + i)] = static_cast<float>(i);
  }
  x[static_cast<size_t>(2 * dim + 20)] = NAN;
  const Shape s{3, dim};
  const auto want = run_softmax(s, x, -1, IsaLevel::kScalar, 1);
  const auto got = run_softmax(s, x, -1, GetParam(), 1);
  expect_close(got, want, 2e-6, 1e-30, "extremes");
  for (int64_t i = 0; i < dim; ++i) EXPECT_TRUE(std::isnan(got[static_cast<size_t>(2 * dim + i)])) << i;
}

TEST_P(SoftmaxVec, InnerAxisKeepsReference) {
  std::mt19937 rng(9);
  const Shape s{2, 5, 7};
  auto x = randv(70, rng);
  std::string name;
  const auto got = run_softmax(s, x, 1, GetParam(), 1, &name);
  EXPECT_EQ(name, "softmax_f32_ref");
  expect_equal(got, run_softmax(s, x, 1, IsaLevel::kScalar, 1), "axis 1");
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(SoftmaxVec);
INSTANTIATE_TEST_SUITE_P(Isa, SoftmaxVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
