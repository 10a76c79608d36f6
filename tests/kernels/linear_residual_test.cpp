// MatMul's and Gemm's input 3, a residual added after the product and bias
// (the importer's fuse_linear_residual): on every kernel set, with one and
// two threads, bit for bit the same op without it followed by the Add's
// sum, over odd M / K / N (edge tiles, short K blocks) and a residual of
// another rank with the output's element count. Gemm with a full C and a
// residual (the packed epilogue has room for one) runs the reference and
// still adds both. Plus the shape errors.
#include <gtest/gtest.h>

#include <random>
#include <string>
#include <vector>

#include "kernel_test_util.h"

namespace synet::test {
namespace {

std::vector<float> rand_floats(size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

struct Linear {
  OpType op = OpType::kMatMul;
  int64_t m = 1, k = 1, n = 1;
  bool bias = false;
  bool trans_b = false;  // Gemm only
  bool full_c = false;   // Gemm only: C a non-constant [M, N]
};

struct Operands {
  std::vector<float> a, b, bias, c, residual;
};

Operands make_operands(const Linear& l, std::mt19937& rng) {
  Operands o;
  o.a = rand_floats(static_cast<size_t>(l.m * l.k), rng);
  o.b = rand_floats(static_cast<size_t>(l.k * l.n), rng);
  o.bias = rand_floats(static_cast<size_t>(l.n), rng);
  o.c = rand_floats(static_cast<size_t>(l.m * l.n), rng);
  o.residual = rand_floats(static_cast<size_t>(l.m * l.n), rng);
  return o;
}

// The op on `isa`, with the residual as input 3 ([1, M, N]: another rank)
// when `with_residual`. `ok` reports infer / create / run.
std::vector<float> run_linear(const Linear& l, const Operands& o, bool with_residual, IsaLevel isa, int threads,
                              std::string* kernel, bool* ok, const Shape* residual_shape = nullptr) {
  OpHarness h;
  h.node.op = l.op;
  if (l.op == OpType::kGemm && l.trans_b) h.node.set_attr_int("transB", 1);
  h.add(Shape{l.m, l.k}, o.a, false);
  h.add(l.trans_b ? Shape{l.n, l.k} : Shape{l.k, l.n}, o.b, true);
  if (l.full_c) {
    h.add(Shape{l.m, l.n}, o.c, false);
  } else if (l.bias) {
    h.add(Shape{l.n}, o.bias, true);
  } else if (with_residual) {
    h.add_absent();
  }
  if (with_residual) h.add(residual_shape != nullptr ? *residual_shape : Shape{1, l.m, l.n}, o.residual, false);
  auto ys = h.run_all(isa, threads, kernel, ok);
  return ys.empty() ? std::vector<float>{} : std::move(ys[0]);
}

class LinearResidual : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(LinearResidual, IsTheProductPlusTheAddsSum) {
  const IsaLevel isa = GetParam();
  std::mt19937 rng(31);
  std::vector<Linear> cases;
  for (int64_t m : {1, 7, 9, 33})
    for (int64_t k : {5, 70})
      for (int64_t n : {3, 50, 100}) {
        cases.push_back({OpType::kMatMul, m, k, n, false});
        cases.push_back({OpType::kMatMul, m, k, n, true});
        cases.push_back({OpType::kGemm, m, k, n, true, true});
        cases.push_back({OpType::kGemm, m, k, n, false, false, true});
      }
  // Deep enough for several K blocks, and a ViT-like out_proj.
  cases.push_back({OpType::kMatMul, 13, 1500, 61, true});
  cases.push_back({OpType::kGemm, 197, 768, 768, true, true});
  for (const Linear& l : cases) {
    SCOPED_TRACE(std::string(l.op == OpType::kGemm ? "Gemm" : "MatMul") + " m " + std::to_string(l.m) + " k " +
                 std::to_string(l.k) + " n " + std::to_string(l.n) + (l.bias ? " bias" : "") +
                 (l.full_c ? " full C" : ""));
    const Operands o = make_operands(l, rng);
    std::string plain_kernel, kernel;
    bool ok = false;
    std::vector<float> want = run_linear(l, o, false, isa, 1, &plain_kernel, &ok);
    ASSERT_TRUE(ok);
    for (size_t i = 0; i < want.size(); ++i) want[i] += o.residual[i];  // the Add
    for (int threads : {1, 2}) {
      const std::vector<float> got = run_linear(l, o, true, isa, threads, &kernel, &ok);
      ASSERT_TRUE(ok) << threads << " threads";
      ASSERT_EQ(got.size(), want.size());
      // Gemm with a full C and a residual runs the reference on a fast set,
      // whose sums are in another order than the packed kernel's.
      const bool exact = !l.full_c || isa == IsaLevel::kScalar;
      for (size_t i = 0; i < got.size(); ++i) {
        if (exact) {
          ASSERT_EQ(got[i], want[i]) << "element " << i << ", " << threads << " threads, kernel " << kernel;
        } else {
          ASSERT_NEAR(got[i], want[i], 1e-4f) << "element " << i << ", " << threads << " threads, kernel " << kernel;
        }
      }
    }
    // The fast kernels keep their packed GEMM; only Gemm with a full C
    // (one residual slot) falls back to the reference.
    if (isa != IsaLevel::kScalar && !l.full_c) {
      EXPECT_EQ(kernel, plain_kernel);
    }
  }
}

TEST(LinearResidualErrors, RejectsResidualsOfAnotherSize) {
  std::mt19937 rng(5);
  const Linear l{OpType::kMatMul, 4, 6, 10, true};
  const Operands o = make_operands(l, rng);
  std::string kernel;
  bool ok = true;
  const Shape short_r{4, 9}, long_r{4, 11}, same{40};
  run_linear(l, o, true, IsaLevel::kScalar, 1, &kernel, &ok, &short_r);
  EXPECT_FALSE(ok);
  run_linear(l, o, true, IsaLevel::kScalar, 1, &kernel, &ok, &long_r);
  EXPECT_FALSE(ok);
  run_linear(l, o, true, IsaLevel::kScalar, 1, &kernel, &ok, &same);
  EXPECT_TRUE(ok) << "any shape with the output's element count";
  const Linear g{OpType::kGemm, 4, 6, 10, true, true};
  run_linear(g, o, true, IsaLevel::kScalar, 1, &kernel, &ok, &short_r);
  EXPECT_FALSE(ok);

  // split outputs take no residual.
  OpHarness h;
  h.node.op = OpType::kMatMul;
  h.node.set_attr_ints("split", {4, 6});
  h.num_outputs = 2;
  h.add(Shape{4, 6}, o.a, false);
  h.add(Shape{6, 10}, o.b, true);
  h.add_absent();
  h.add(Shape{4, 10}, o.residual, false);
  h.run_all(IsaLevel::kScalar, 1, &kernel, &ok);
  EXPECT_FALSE(ok);
}

INSTANTIATE_TEST_SUITE_P(AllIsas, LinearResidual, ::testing::ValuesIn(runnable_isas(true)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_name(i.param)); });

}  // namespace
}  // namespace synet::test
