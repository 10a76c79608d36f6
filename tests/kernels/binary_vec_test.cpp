// Binary elementwise Add/Sub/Mul/Div: each optimized kernel set against the
// reference, exactly (the same IEEE operation per element), for the layouts
// the vector kernels take (same shape, scalar on either side, per-channel
// NCHW [C,1,1] / [1,C,1,1], row broadcast, outer-product broadcasts) and
// one-element scalars, with sizes that leave every vector tail. Pow and Equal (and integer types) keep binary_ref.
#include <gtest/gtest.h>

#include <random>

#include "vecops_test_util.h"

namespace synet::test {
namespace {

class BinaryVec : public VecIsaTest {};

std::vector<float> run_binary(OpType op, const Shape& sa, const std::vector<float>& a, const Shape& sb,
                              const std::vector<float>& b, bool b_const, IsaLevel isa, int threads,
                              std::string* name = nullptr) {
  VecOpRun r(op);
  r.input(sa, a).input(sb, b, b_const);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

TEST_P(BinaryVec, EveryLayoutExact) {
  struct Layout {
    Shape a, b;
  };
  const Layout layouts[] = {
      {{1}, {1}},
      {{17}, {17}},
      {{3, 197, 33}, {3, 197, 33}},
      {{2, 7, 15}, {}},                      // scalar b
      {{}, {2, 7, 15}},                      // scalar a
      {{1, 24, 15, 17}, {1, 24, 1, 1}},      // SE-block channel scale
      {{1, 16, 7, 7}, {16, 1, 1}},           // per-channel bias
      {{1, 197, 768}, {768}},                // row bias (ViT)
      {{1, 40, 33, 33}, {1, 40, 33, 33}},    // large: threaded
      {{4, 1, 5}, {1, 3, 1}},                // outer-product broadcast: b's inner stride 0, a's 1
      {{5, 1}, {1, 6}},
      {{3, 5, 2}, {3, 1, 2}},
  };
  std::mt19937 rng(51);
  for (OpType op : {OpType::kAdd, OpType::kSub, OpType::kMul, OpType::kDiv}) {
    for (const Layout& l : layouts) {
      for (bool swap : {false, true}) {
        const Shape& sa = swap ? l.b : l.a;
        const Shape& sb = swap ? l.a : l.b;
        auto a = randv(static_cast<size_t>(sa.numel()), rng, -3.f, 3.f);
        auto b = randv(static_cast<size_t>(sb.numel()), rng, 0.25f, 3.f);
        if (b.size() > 3) b[2] = 0.f;  // x / 0 = inf or NaN on both paths
        if (a.size() > 4) a[4] = NAN;
        std::string name;
        const auto want = run_binary(op, sa, a, sb, b, true, IsaLevel::kScalar, 1);
        const auto got = run_binary(op, sa, a, sb, b, true, GetParam(), 1, &name);
        const std::string what = std::string(op_type_name(op)) + " " + sa.to_string() + " " + sb.to_string();
        EXPECT_EQ(name, std::string("binary_f32__") + isa_name(GetParam())) << what;
        expect_equal(got, want, what);
        expect_bitwise(run_binary(op, sa, a, sb, b, false, GetParam(), 3), got, what + " 3 threads");
      }
    }
  }
}

TEST_P(BinaryVec, PowAndEqualKeepReference) {
  for (OpType op : {OpType::kPow, OpType::kEqual}) {
    std::string name;
    run_binary(op, {4}, {1, 2, 3, 4}, {1}, {2}, true, GetParam(), 1, &name);  // Equal's bool output fits the buffer
    EXPECT_EQ(name, "binary_ref") << op_type_name(op);
  }
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(BinaryVec);
INSTANTIATE_TEST_SUITE_P(Isa, BinaryVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
