// LayerNorm over the last axis: each optimized kernel set against the
// reference (which keeps double statistics), over row lengths with every
// vector tail, with and without bias, on rows offset far from zero (the
// variance must be centred, not E[x^2] - mean^2). Tolerance: |error| <=
// 4e-6 * (1 + |y|) (float statistics over up to 768 elements). One vs three
// threads must be bit-identical.
#include <gtest/gtest.h>

#include <random>

#include "vecops_test_util.h"

namespace synet::test {
namespace {

class LayerNormVec : public VecIsaTest {};

struct LnCase {
  Shape x;
  bool bias;
  float offset, spread;
};

std::vector<float> run_ln(const LnCase& c, const std::vector<float>& x, const std::vector<float>& g,
                          const std::vector<float>& b, IsaLevel isa, int threads, std::string* name = nullptr) {
  VecOpRun r(OpType::kLayerNormalization);
  const int64_t n = c.x[c.x.rank - 1];
  r.input(c.x, x).input(Shape{n}, g, true);
  if (c.bias) r.input(Shape{n}, b, true);
  r.node().set_attr_int("axis", -1);
  r.node().set_attr_float("epsilon", 1e-6f);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

void check(const LnCase& c, IsaLevel isa, std::mt19937& rng) {
  const int64_t n = c.x[c.x.rank - 1];
  auto x = randv(static_cast<size_t>(c.x.numel()), rng, c.offset - c.spread, c.offset + c.spread);
  auto g = randv(static_cast<size_t>(n), rng, 0.5f, 1.5f);
  auto b = randv(static_cast<size_t>(n), rng, -0.5f, 0.5f);
  std::string name;
  const auto want = run_ln(c, x, g, b, IsaLevel::kScalar, 1);
  const auto got = run_ln(c, x, g, b, isa, 1, &name);
  EXPECT_EQ(name, std::string("layernorm_f32__") + isa_name(isa));
  const std::string what = c.x.to_string() + (c.bias ? " bias" : "") + " offset " + std::to_string(c.offset);
  expect_close(got, want, 4e-6, 4e-6, what);
  expect_bitwise(run_ln(c, x, g, b, isa, 3), got, what + " 3 threads");
}

TEST_P(LayerNormVec, RowLengthsWithTails) {
  std::mt19937 rng(21);
  for (int64_t n : {2, 15, 16, 17, 33, 64, 197, 768, 1000})
    for (bool bias : {true, false}) check({Shape{5, n}, bias, 0.f, 2.f}, GetParam(), rng);
}

TEST_P(LayerNormVec, OffsetRowsKeepTheirVariance) {
  std::mt19937 rng(22);
  for (float offset : {10.f, 300.f}) check({Shape{7, 768}, true, offset, 1.f}, GetParam(), rng);
}

TEST_P(LayerNormVec, VitShape) {
  std::mt19937 rng(23);
  check({Shape{1, 197, 768}, true, 0.1f, 3.f}, GetParam(), rng);
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(LayerNormVec);
INSTANTIATE_TEST_SUITE_P(Isa, LayerNormVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
