// GELU (exact erf form; the op accepts approximate = 'none' only, so there is
// no tanh form to vectorise): each optimized kernel set against the
// reference (std::erf) over lengths with every vector tail and inputs out to
// +-10. Tolerance: |error| <= 2e-7 * |x| + 4e-7 * |y| + 1e-30, which is what
// an erf with |error| <= 3e-7 allows through 0.5 * x * (1 + erf(x / sqrt 2)):
// GELU's is vec_math.h's verf_rational (3.0e-7 on the fitting script's grid;
// this test is its accuracy test: one coefficient off by 2e-4 relative fails
// it). One vs three threads must be bit-identical.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "vecops_test_util.h"

namespace synet::test {
namespace {

class GeluVec : public VecIsaTest {};

std::vector<float> run_gelu(const std::vector<float>& x, IsaLevel isa, int threads, std::string* name = nullptr) {
  VecOpRun r(OpType::kGelu);
  r.input(Shape{static_cast<int64_t>(x.size())}, x);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

void check(const std::vector<float>& x, IsaLevel isa, const std::string& what) {
  std::string name;
  const auto want = run_gelu(x, IsaLevel::kScalar, 1);
  const auto got = run_gelu(x, isa, 1, &name);
  EXPECT_EQ(name, std::string("gelu_f32__") + isa_name(isa));
  ASSERT_EQ(got.size(), x.size());
  size_t bad = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    if (same_float(got[i], want[i])) continue;  // also +-inf, NaN
    const double tol = 2e-7 * std::fabs(x[i]) + 4e-7 * std::fabs(want[i]) + 1e-30;
    if (!(std::fabs(static_cast<double>(got[i]) - want[i]) <= tol) && ++bad <= 3)
      ADD_FAILURE() << what << ": gelu(" << x[i] << ") got " << got[i] << " want " << want[i];
  }
  EXPECT_EQ(bad, 0u) << what;
  expect_bitwise(run_gelu(x, isa, 3), got, what + " 3 threads");
}

TEST_P(GeluVec, LengthsWithTails) {
  std::mt19937 rng(31);
  for (size_t n : {1, 15, 16, 17, 33, 197, 768, 4099, 100003}) check(randv(n, rng, -6.f, 6.f), GetParam(), "n " + std::to_string(n));
}

TEST_P(GeluVec, DenseGridAndSpecialValues) {
  std::vector<float> x;
  for (float v = -10.f; v <= 10.f; v += 1.f / 512) x.push_back(v);
  for (float v : {0.f, -0.f, 1e-30f, -1e-30f, 1e-8f, 3.9f, -3.9f, 50.f, -50.f, INFINITY, NAN}) x.push_back(v);
  check(x, GetParam(), "grid");
  const auto y = run_gelu({-INFINITY, INFINITY, NAN}, GetParam(), 1);
  EXPECT_TRUE(std::isnan(y[0]));  // -inf * 0, as in the reference
  EXPECT_EQ(y[1], INFINITY);
  EXPECT_TRUE(std::isnan(y[2]));
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(GeluVec);
INSTANTIATE_TEST_SUITE_P(Isa, GeluVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
