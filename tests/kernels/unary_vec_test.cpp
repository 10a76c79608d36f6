// Unary activations and Clip: each optimized kernel set against the
// reference over lengths with every vector tail, and the polynomial
// functions against double-precision libm over dense grids.
// Tolerances: exact for Relu, Neg, HardSigmoid, HardSwish and Clip (same
// float operations in the same order; NaN passes through); Sigmoid relative
// 6e-7 (+1e-30 for the tails vexp's clamp keeps finite); Tanh and Erf
// |error| <= 3e-7 against the double-precision value (measured ~1.5e-7).
// Exp and Sqrt stay on the reference kernel. Three threads must give the
// same bits as one.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "str_cat.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

class UnaryVec : public VecIsaTest {};

struct UnaryCase {
  OpType op;
  double rel, abs;  // 0, 0: exact
  float alpha = 0.2f, beta = 0.5f;
};

std::vector<float> run_unary(const UnaryCase& c, const std::vector<float>& x, IsaLevel isa, int threads,
                             std::string* name = nullptr) {
  VecOpRun r(c.op);
  r.input(Shape{static_cast<int64_t>(x.size())}, x);
  if (c.op == OpType::kHardSigmoid) {
    r.node().set_attr_float("alpha", c.alpha);
    r.node().set_attr_float("beta", c.beta);
  }
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

std::vector<float> inputs(size_t n, std::mt19937& rng) {
  auto x = randv(n, rng, -9.f, 9.f);
  const float special[] = {0.f, -0.f, NAN, INFINITY, -INFINITY, -3.f, 3.f, 1e-20f, -100.f, 100.f};
  for (size_t i = 0; i < n && i < 10; ++i) x[i * 7 % n] = special[i];
  return x;
}

const UnaryCase kCases[] = {
    {OpType::kRelu, 0, 0},         {OpType::kNeg, 0, 0},          {OpType::kHardSwish, 0, 0},
    {OpType::kHardSigmoid, 0, 0},  {OpType::kHardSigmoid, 0, 0, 0.1666667f, 0.5f},
    {OpType::kSigmoid, 6e-7, 1e-30}, {OpType::kTanh, 0, 3e-7},     {OpType::kErf, 0, 3e-7},
};

TEST_P(UnaryVec, EveryOpAgainstReference) {
  std::mt19937 rng(41);
  for (const UnaryCase& c : kCases) {
    for (size_t n : {1, 15, 16, 17, 33, 197, 768, 100003}) {
      const auto x = inputs(n, rng);
      std::string name;
      const auto want = run_unary(c, x, IsaLevel::kScalar, 1);
      const auto got = run_unary(c, x, GetParam(), 1, &name);
      const std::string what = std::string(op_type_name(c.op)) + " n " + std::to_string(n);
      EXPECT_EQ(name, std::string("unary_f32__") + isa_name(GetParam())) << what;
      if (c.rel == 0 && c.abs == 0)
        expect_equal(got, want, what);
      else
        expect_close(got, want, c.rel, c.abs, what);
      expect_bitwise(run_unary(c, x, GetParam(), 3), got, what + " 3 threads");
    }
  }
}

// The approximations themselves, against double precision.
TEST_P(UnaryVec, ErfAndTanhAccuracyOverDenseGrid) {
  std::vector<float> x;
  for (float v = -12.f; v <= 12.f; v += 1.f / 4096) x.push_back(v);
  for (float v = 1e-30f; v < 1e-2f; v *= 1.7f) x.push_back(v);
  for (OpType op : {OpType::kErf, OpType::kTanh}) {
    const auto got = run_unary({op, 0, 0}, x, GetParam(), 2);
    double worst = 0, worst_rel_small = 0;
    for (size_t i = 0; i < x.size(); ++i) {
      const double want = op == OpType::kErf ? std::erf(static_cast<double>(x[i])) : std::tanh(static_cast<double>(x[i]));
      const double err = std::fabs(got[i] - want);
      worst = std::max(worst, err);
      if (std::fabs(x[i]) < 0.5f && want != 0) worst_rel_small = std::max(worst_rel_small, err / std::fabs(want));
    }
    EXPECT_LE(worst, 3e-7) << op_type_name(op);
    // Near 0 the polynomial branch keeps relative accuracy (no 1 - e cancellation).
    EXPECT_LE(worst_rel_small, 4e-7) << op_type_name(op);
    RecordProperty(cat(op_type_name(op), "_max_abs_error"), cat(worst, " (rel near 0: ", worst_rel_small, ")"));
  }
}

TEST_P(UnaryVec, ClipIsExactWithEveryBoundForm) {
  std::mt19937 rng(42);
  for (size_t n : {1, 17, 197, 100003}) {
    const auto x = inputs(n, rng);
    for (int form = 0; form < 4; ++form) {
      auto run = [&](IsaLevel isa, int threads, std::string* name) {
        VecOpRun r(OpType::kClip);
        r.input(Shape{static_cast<int64_t>(n)}, x);
        if (form == 0) r.input(Shape{}, {-1.5f}, true).input(Shape{}, {2.f}, true);   // constant min, max
        if (form == 1) r.absent().input(Shape{}, {6.f}, true);                        // max only (ReLU6-like)
        if (form == 2) r.input(Shape{}, {0.5f}).input(Shape{}, {-0.5f});              // runtime, min > max
        auto y = r.run(isa, threads);
        if (name) *name = r.kernel_name();
        return y;
      };
      std::string name;
      const auto got = run(GetParam(), 1, &name);
      const std::string what = "clip form " + std::to_string(form) + " n " + std::to_string(n);
      EXPECT_EQ(name, std::string("clip_f32__") + isa_name(GetParam())) << what;
      expect_equal(got, run(IsaLevel::kScalar, 1, nullptr), what);
      expect_bitwise(run(GetParam(), 3, nullptr), got, what);
    }
  }
}

TEST_P(UnaryVec, ExpAndSqrtKeepReference) {
  for (OpType op : {OpType::kExp, OpType::kSqrt}) {
    std::string name;
    run_unary({op, 0, 0}, {1.f, 2.f}, GetParam(), 1, &name);
    EXPECT_EQ(name, "unary_ref") << op_type_name(op);
  }
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(UnaryVec);
INSTANTIATE_TEST_SUITE_P(Isa, UnaryVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
