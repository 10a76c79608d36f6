// Packed GEMM (kernels/common/sgemm.*) against sgemm_ref for every kernel set
// this CPU runs: random and prime shapes with edge tiles, packed and raw
// operands, transposes, every epilogue, 1 vs 2 threads (bit-identical), and
// the Conv / MatMul / Gemm fast paths against the scalar op kernels.
#include <gtest/gtest.h>

#include <ostream>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/sgemm.h"
#include "ops/op_def.h"
#include "ref/sgemm_ref.h"
#include "thread_pool.h"
#include "kernel_test_util.h"

namespace synet {


namespace {

using namespace test;  // NOLINT(google-build-using-namespace)




enum class Ep { kNone, kRowBias, kColBias, kResidualRelu, kClip, kHardSwish, kAll };
const Ep kAllEps[] = {Ep::kNone, Ep::kRowBias, Ep::kColBias, Ep::kResidualRelu, Ep::kClip, Ep::kHardSwish, Ep::kAll};

struct Problem {
  int64_t m, n, k;
  std::vector<float> a, b, rb, cb, res;
  SgemmEpilogue ep;
};

Problem make_problem(int64_t m, int64_t n, int64_t k, Ep e, std::mt19937& rng) {
  Problem p{m, n, k, randv(static_cast<size_t>(m * k), rng), randv(static_cast<size_t>(k * n), rng), {}, {}, {}, {}};
  p.rb = randv(static_cast<size_t>(m), rng);
  p.cb = randv(static_cast<size_t>(n), rng);
  p.res = randv(static_cast<size_t>(m * n), rng);
  const bool all = e == Ep::kAll;
  if (e == Ep::kRowBias || all) p.ep.row_bias = p.rb.data();
  if (e == Ep::kColBias || all) p.ep.col_bias = p.cb.data();
  if (e == Ep::kResidualRelu || all) {
    p.ep.residual = p.res.data();
    p.ep.ld_residual = n;
  }
  if (e == Ep::kResidualRelu) p.ep.act = ConvActivation::kRelu;
  if (e == Ep::kClip) {
    p.ep.act = ConvActivation::kClip;
    p.ep.clip_min = -0.5f;
    p.ep.clip_max = 0.75f;
  }
  if (e == Ep::kHardSwish || all) p.ep.act = ConvActivation::kHardSwish;
  return p;
}

// c * K * eps * max|a| * max|b| for the sum, plus a few ulps for the epilogue.
void expect_close(const std::vector<float>& got, const std::vector<float>& want, int64_t k, const std::string& what) {
  const float eps = std::numeric_limits<float>::epsilon();
  const float tol = 4.f * static_cast<float>(k + 4) * eps;  // inputs are in [-1, 1]
  size_t bad = 0;
  for (size_t i = 0; i < want.size(); ++i) {
    const float t = tol + 8.f * eps * std::fabs(want[i]);
    if (!(std::fabs(got[i] - want[i]) <= t)) {
      if (bad++ < 3) ADD_FAILURE() << what << ": element " << i << " got " << got[i] << " want " << want[i];
    }
  }
  EXPECT_EQ(bad, 0u) << what;
}

// Runs C = A·B through the driver with the requested operand forms.
// linear: the linear layers' plan (sgemm_plan_linear: longer K blocks).
std::vector<float> run_driver(IsaLevel isa, const Problem& p, bool pack_a, bool pack_b, bool trans_a, bool trans_b,
                              int threads, ThreadPool* pool, bool linear = false) {
  const SgemmPlan plan = linear ? sgemm_plan_linear(isa, nullptr, p.m, p.n, p.k, threads)
                                : sgemm_plan(isa, nullptr, p.m, p.n, p.k, threads);
  // Transposed copies, when the operand is to be read transposed.
  std::vector<float> at(p.a.size()), bt(p.b.size());
  for (int64_t i = 0; i < p.m; ++i)
    for (int64_t q = 0; q < p.k; ++q) at[static_cast<size_t>(q * p.m + i)] = p.a[static_cast<size_t>(i * p.k + q)];
  for (int64_t q = 0; q < p.k; ++q)
    for (int64_t j = 0; j < p.n; ++j) bt[static_cast<size_t>(j * p.k + q)] = p.b[static_cast<size_t>(q * p.n + j)];
  const float* a_src = trans_a ? at.data() : p.a.data();
  const int64_t lda = trans_a ? p.m : p.k;
  const float* b_src = trans_b ? bt.data() : p.b.data();
  const int64_t ldb = trans_b ? p.k : p.n;

  AlignedFloats pa(pack_a ? plan.packed_a_floats() : 0), pb(pack_b ? plan.packed_b_floats() : 0);
  SgemmOperand ao{a_src, lda, trans_a, false}, bo{b_src, ldb, trans_b, false};
  if (pack_a) {
    sgemm_pack_a(plan, a_src, lda, trans_a, pa.data());
    ao = {pa.data(), 0, false, true};
  }
  if (pack_b) {
    sgemm_pack_b(plan, b_src, ldb, trans_b, 1.f, pb.data());
    bo = {pb.data(), 0, false, true};
  }
  Scratch scratch(plan.scratch_bytes());
  std::vector<float> c(static_cast<size_t>(p.m * p.n), std::nanf(""));
  sgemm_run(plan, ao, bo, c.data(), p.n, p.ep, scratch.get(), pool);
  return c;
}

std::vector<float> run_ref(const Problem& p) {
  std::vector<float> c(static_cast<size_t>(p.m * p.n));
  sgemm_ref(p.m, p.n, p.k, p.a.data(), p.k, p.b.data(), p.n, c.data(), p.n, p.ep);
  return c;
}


class SgemmIsaTest : public ::testing::TestWithParam<IsaLevel> {
 public:
  static const char* isa_name_local(IsaLevel i) {
    switch (i) {
      case IsaLevel::kScalar: return "scalar";
      case IsaLevel::kAvx2: return "avx2";
      case IsaLevel::kAvx512: return "avx512";
      case IsaLevel::kNeon: return "neon";
    }
    return "?";
  }

 protected:
  void SetUp() override {
    if (!cpu_runs(GetParam())) GTEST_SKIP() << "this CPU (or build) lacks " << isa_name_local(GetParam());
  }
};

TEST_P(SgemmIsaTest, RandomShapesAllEpiloguesAllOperandForms) {
  std::mt19937 rng(1234 + static_cast<unsigned>(GetParam()));
  std::uniform_int_distribution<int64_t> dim(1, 130);
  ThreadPool pool(2);
  for (int iter = 0; iter < 40; ++iter) {
    const int64_t m = dim(rng), n = dim(rng), k = dim(rng);
    const Ep e = kAllEps[iter % 7];
    const Problem p = make_problem(m, n, k, e, rng);
    const auto want = run_ref(p);
    const bool pack_a = (iter & 1) != 0, pack_b = (iter & 2) != 0;
    const bool trans_a = (iter & 4) != 0, trans_b = (iter & 8) != 0;
    const std::string what = "m=" + std::to_string(m) + " n=" + std::to_string(n) + " k=" + std::to_string(k) +
                             " ep=" + std::to_string(static_cast<int>(e)) + " pa=" + std::to_string(pack_a) +
                             " pb=" + std::to_string(pack_b) + " ta=" + std::to_string(trans_a) +
                             " tb=" + std::to_string(trans_b);
    const auto one = run_driver(GetParam(), p, pack_a, pack_b, trans_a, trans_b, 1, nullptr);
    expect_close(one, want, k, what);
    const auto two = run_driver(GetParam(), p, pack_a, pack_b, trans_a, trans_b, 2, &pool);
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "threads changed bits: " << what;
  }
}

TEST_P(SgemmIsaTest, PrimesAndTileEdges) {
  std::mt19937 rng(99);
  const SgemmUkernel& uk = sgemm_ukernel(GetParam());
  const int64_t mr = uk.mr, nr = uk.nr;
  // Around one tile and one K block, plus primes that leave ragged edges everywhere.
  const int64_t ms[] = {1, mr - 1, mr, mr + 1, 2 * mr + 3, 37, 131};
  const int64_t ns[] = {1, nr - 1, nr, nr + 1, 2 * nr + 1, 53, 127};
  const int64_t ks[] = {1, 2, 7, 127, 129, 257, 521};
  ThreadPool pool(2);
  int idx = 0;
  for (int64_t m : ms)
    for (int64_t n : ns) {
      const int64_t k = ks[idx % 7];
      const Ep e = kAllEps[idx % 7];
      ++idx;
      if (m < 1 || n < 1) continue;
      const Problem p = make_problem(m, n, k, e, rng);
      const auto want = run_ref(p);
      const std::string what = "m=" + std::to_string(m) + " n=" + std::to_string(n) + " k=" + std::to_string(k);
      expect_close(run_driver(GetParam(), p, idx % 2 == 0, idx % 3 != 0, false, false, 2, &pool), want, k, what);
    }
}

TEST_P(SgemmIsaTest, ModelShapes) {
  std::mt19937 rng(7);
  ThreadPool pool(2);
  // 1x1 conv 1024->256 @30x40 (A = packed weights, B = activations), and a
  // ViT linear (A = activations, B = packed weights).
  {
    const Problem p = make_problem(256, 1200, 1024, Ep::kAll, rng);
    const auto two = run_driver(GetParam(), p, true, false, false, false, 2, &pool);
    expect_close(two, run_ref(p), 1024, "conv1x1");
    // C (1.2 MB) is larger than L2 here, which lengthens the K blocks; the
    // thread count must still not change a bit.
    const auto one = run_driver(GetParam(), p, true, false, false, false, 1, nullptr);
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "threads changed bits";
  }
  {
    const Problem p = make_problem(197, 768, 768, Ep::kColBias, rng);
    expect_close(run_driver(GetParam(), p, false, true, false, false, 2, &pool), run_ref(p), 768, "vit");
  }
}

// The linear layers' plan: raw A times packed B with K blocks several times
// longer than sgemm_plan's (K = 2500 makes 4 of 628 with the default 512 KB
// L2), against the reference, with every epilogue, odd M and N and a
// transposed A, and bit for bit the same on one thread and two.
TEST_P(SgemmIsaTest, LinearPlanLongKBlocks) {
  std::mt19937 rng(4321);
  ThreadPool pool(2);
  const int64_t shapes[][3] = {{37, 101, 2500}, {197, 50, 1031}, {1, 77, 3072}, {9, 1, 700}};
  int idx = 0;
  for (const auto& s : shapes) {
    const int64_t m = s[0], n = s[1], k = s[2];
    const SgemmPlan lin = sgemm_plan_linear(GetParam(), nullptr, m, n, k, 2);
    EXPECT_GE(lin.kc, sgemm_plan(GetParam(), nullptr, m, n, k, 2).kc);
    const Problem p = make_problem(m, n, k, kAllEps[idx % 7], rng);
    const bool trans_a = idx % 2 == 1;
    ++idx;
    const std::string what = "m=" + std::to_string(m) + " n=" + std::to_string(n) + " k=" + std::to_string(k);
    const auto two = run_driver(GetParam(), p, false, true, trans_a, false, 2, &pool, true);
    expect_close(two, run_ref(p), k, what);
    const auto one = run_driver(GetParam(), p, false, true, trans_a, false, 1, nullptr, true);
    EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "threads changed bits: " << what;
  }
}

// A read in place by the micro-kernel (SgemmOperand::in_place, the pixel-major
// 1x1 convolution's X): every kernel of the set that has fn_strided_a, tile
// edges in M and N, several K blocks, a row stride past M, every epilogue;
// bit for bit the same as the packed-A path (same FMAs in the same order)
// and on one thread and two.
TEST_P(SgemmIsaTest, InPlaceTransposedA) {
  std::vector<const SgemmUkernel*> kernels{&sgemm_ukernel(GetParam())};
  if (const SgemmUkernel* narrow = sgemm_ukernel_narrow(GetParam())) kernels.push_back(narrow);
  std::mt19937 rng(77);
  ThreadPool pool(2);
  int tested = 0, idx = 0;
  for (const SgemmUkernel* uk : kernels) {
    if (uk->fn_strided_a == nullptr) continue;
    const int64_t shapes[][3] = {{1, 33, 7},   {uk->mr - 1, uk->nr + 1, 129}, {uk->mr + 1, 2 * uk->nr - 1, 1031},
                                 {49, 512, 300}, {196, 100, 2500},              {37, 1, 64}};
    for (const auto& sh : shapes) {
      const int64_t m = sh[0], n = sh[1], k = sh[2], lda = m + 5;
      const Problem p = make_problem(m, n, k, kAllEps[idx++ % 7], rng);
      const SgemmPlan plan = sgemm_plan_linear_for(*uk, nullptr, m, n, k, 2);
      std::vector<float> at(static_cast<size_t>(k * lda), std::nanf(""));  // the padding must never be read
      for (int64_t i = 0; i < m; ++i)
        for (int64_t q = 0; q < k; ++q) at[static_cast<size_t>(q * lda + i)] = p.a[static_cast<size_t>(i * k + q)];
      AlignedFloats pb(plan.packed_b_floats()), pa(plan.packed_a_floats());
      sgemm_pack_b(plan, p.b.data(), n, false, 1.f, pb.data());
      sgemm_pack_a(plan, at.data(), lda, true, pa.data());
      const SgemmOperand b{pb.data(), 0, false, true};
      auto run = [&](const SgemmOperand& a, ThreadPool* tp) {
        Scratch scratch(plan.scratch_bytes());
        std::vector<float> c(static_cast<size_t>(m * n), std::nanf(""));
        sgemm_run(plan, a, b, c.data(), n, p.ep, scratch.get(), tp);
        return c;
      };
      const std::string what = std::string(uk->name) + " m=" + std::to_string(m) + " n=" + std::to_string(n) +
                               " k=" + std::to_string(k);
      const auto two = run(SgemmOperand{at.data(), lda, true, false, nullptr, nullptr, true}, &pool);
      expect_close(two, run_ref(p), k, what);
      const auto one = run(SgemmOperand{at.data(), lda, true, false, nullptr, nullptr, true}, nullptr);
      EXPECT_EQ(0, std::memcmp(one.data(), two.data(), one.size() * sizeof(float))) << "threads changed bits: " << what;
      const auto packed = run(SgemmOperand{pa.data(), 0, false, true}, &pool);
      EXPECT_EQ(0, std::memcmp(packed.data(), two.data(), two.size() * sizeof(float))) << "differs from packed A: " << what;
      ++tested;
    }
  }
  if (tested == 0) GTEST_SKIP() << "no in-place A kernel in this set";
}

// sgemm_plan_linear: B panels of at most a quarter of L2 and 1024 deep, even
// K blocks, never shorter than sgemm_plan's, the same for any thread count,
// and the packed A block (mc x kc) still in half of L2.
TEST(SgemmPlan, LinearKBlocksStreamBFromL2) {
  CpuFeatures cpu;
  cpu.l1d_bytes = 48 * 1024;
  cpu.l2_bytes = 1024 * 1024;
  for (IsaLevel isa : {IsaLevel::kScalar, IsaLevel::kAvx512}) {
    const int nr = sgemm_ukernel(isa).nr;
    for (int64_t k : {64, 768, 3072, 5000}) {
      const SgemmPlan lin = sgemm_plan_linear(isa, &cpu, 197, 768, k, 2);
      const SgemmPlan std_plan = sgemm_plan(isa, &cpu, 197, 768, k, 2);
      const std::string what = std::string(isa_name(isa)) + " k=" + std::to_string(k);
      EXPECT_LE(lin.kc * nr * static_cast<int64_t>(sizeof(float)), static_cast<int64_t>(cpu.l2_bytes / 4)) << what;
      EXPECT_LE(lin.kc, std::min<int64_t>(k, 1024)) << what;
      EXPECT_GE(lin.kc, std_plan.kc) << what;
      const int64_t blocks = (k + lin.kc - 1) / lin.kc;
      EXPECT_LT(k - (blocks - 1) * lin.kc, lin.kc + 4) << what;
      EXPECT_GT(k - (blocks - 1) * lin.kc, lin.kc - 4 * blocks) << "uneven K blocks: " << what;
      // The packed A block in half of L2, or all of M with a B panel in 90 % of it.
      const int64_t a_bytes = lin.mc * lin.kc * static_cast<int64_t>(sizeof(float));
      const int64_t b_bytes = nr * lin.kc * static_cast<int64_t>(sizeof(float));
      EXPECT_TRUE(a_bytes <= static_cast<int64_t>(cpu.l2_bytes / 2) ||
                  (lin.mc >= 197 && a_bytes + b_bytes <= static_cast<int64_t>(cpu.l2_bytes) * 9 / 10))
          << what << " mc " << lin.mc;
      EXPECT_EQ(sgemm_plan_linear(isa, &cpu, 197, 768, k, 1).kc, lin.kc) << "K blocks must not depend on threads";
    }
  }
  // The ViT's layers on a 1 MB L2 with the 8x48 kernel: K = 768 in one
  // block, fc2's 3072 in three of 1024.
  if (sgemm_ukernel(IsaLevel::kAvx512).nr == 48) {
    EXPECT_EQ(sgemm_plan_linear(IsaLevel::kAvx512, &cpu, 197, 3072, 768, 2).kc, 768);
    EXPECT_EQ(sgemm_plan_linear(IsaLevel::kAvx512, &cpu, 197, 768, 3072, 2).kc, 1024);
    // fc1's 197 rows in one M block (614 KB of A, a 147 KB B panel); fc2's
    // K blocks of 1024 would need 1015 KB, so two.
    EXPECT_EQ(sgemm_plan_linear(IsaLevel::kAvx512, &cpu, 197, 3072, 768, 2).mc, 200);
    EXPECT_LT(sgemm_plan_linear(IsaLevel::kAvx512, &cpu, 197, 768, 3072, 2).mc, 197);
  }
}

// K blocks: a B panel in half of L1, or in all of it once C is larger than
// L2 (each K block is a round trip of C through memory); never longer than K.
TEST(SgemmPlan, KBlockFollowsTheCacheSizes) {
  CpuFeatures cpu;
  cpu.l1d_bytes = 48 * 1024;
  cpu.l2_bytes = 1024 * 1024;
  const IsaLevel isa = IsaLevel::kScalar;
  const int nr = sgemm_ukernel(isa).nr;
  const int64_t half_l1 = static_cast<int64_t>(cpu.l1d_bytes / 2 / (sizeof(float) * nr)) / 8 * 8;
  const SgemmPlan small_c = sgemm_plan(isa, &cpu, 64, 64, 8 * half_l1, 2);
  EXPECT_LE(small_c.kc * nr * static_cast<int64_t>(sizeof(float)), static_cast<int64_t>(cpu.l1d_bytes / 2));
  EXPECT_GE(small_c.kc, half_l1 * 3 / 4);
  // A longer K over the same small C: B panels of three quarters of L1.
  const SgemmPlan long_k = sgemm_plan(isa, &cpu, 64, 64, 8 * half_l1 + 8, 2);
  EXPECT_LE(long_k.kc * nr * static_cast<int64_t>(sizeof(float)), static_cast<int64_t>(cpu.l1d_bytes * 3 / 4));
  EXPECT_GT(long_k.kc, small_c.kc * 5 / 4);
  const SgemmPlan big_c = sgemm_plan(isa, &cpu, 2048, 1200, 4096, 2);
  EXPECT_LE(big_c.kc * nr * static_cast<int64_t>(sizeof(float)), static_cast<int64_t>(cpu.l1d_bytes));
  EXPECT_GT(big_c.kc, small_c.kc * 3 / 2);
  EXPECT_EQ(sgemm_plan(isa, &cpu, 2048, 1200, 4096, 1).kc, big_c.kc) << "K blocks must not depend on threads";
  EXPECT_EQ(sgemm_plan(isa, &cpu, 2048, 1200, 100, 2).kc, 100);
}

// A set with a second, narrower micro-kernel uses whichever computes fewer
// padded multiplies (both run at the FMA peak in cache), whatever the thread
// count; and sgemm_plan_for keeps the one given.
TEST(SgemmPlan, NarrowKernelWhenItPadsLess) {
  const SgemmUkernel* narrow = sgemm_ukernel_narrow(IsaLevel::kAvx512);
  if (narrow == nullptr || !isa_supported(IsaLevel::kAvx512, cpu_features())) GTEST_SKIP() << "no narrow kernel";
  const SgemmUkernel& wide = sgemm_ukernel(IsaLevel::kAvx512);
  auto padded = [](const SgemmUkernel& u, int64_t m, int64_t n) {
    return ((m + u.mr - 1) / u.mr * u.mr) * ((n + u.nr - 1) / u.nr * u.nr);
  };
  // resnet50's 14x14 layers: 196 pixels x 256 channels pad 10 % less on 12x32.
  ASSERT_LT(padded(*narrow, 196, 256) * 102 / 100, padded(wide, 196, 256));
  for (int threads : {1, 2, 3}) {
    EXPECT_EQ(sgemm_plan(IsaLevel::kAvx512, nullptr, 196, 256, 2304, threads).uk.nr, narrow->nr) << threads;
    // The ViT's 197 tokens x 768: the wide kernel pads less.
    EXPECT_EQ(sgemm_plan(IsaLevel::kAvx512, nullptr, 197, 768, 768, threads).uk.nr, wide.nr) << threads;
  }
  // Equal padding (M and N multiples of both): the wide kernel stays.
  EXPECT_EQ(sgemm_plan(IsaLevel::kAvx512, nullptr, 96, 96, 64, 1).uk.nr, wide.nr);
  const SgemmPlan kept = sgemm_plan_for(*narrow, nullptr, 196, 288, 2304, 2);
  EXPECT_EQ(kept.uk.nr, narrow->nr);
  EXPECT_EQ(kept.n, 288);
}

TEST_P(SgemmIsaTest, EmptyReductionIsEpilogueOfZero) {
  std::mt19937 rng(5);
  Problem p = make_problem(3, 5, 1, Ep::kAll, rng);
  p.k = 0;
  const SgemmPlan plan = sgemm_plan(GetParam(), nullptr, 3, 5, 0, 1);
  std::vector<float> c(15);
  sgemm_run(plan, {p.a.data(), 0, false, false}, {p.b.data(), 5, false, false}, c.data(), 5, p.ep, nullptr,
            nullptr);
  const auto want = run_ref(p);
  for (size_t i = 0; i < c.size(); ++i) EXPECT_FLOAT_EQ(c[i], want[i]);
}

INSTANTIATE_TEST_SUITE_P(AllIsas, SgemmIsaTest, ::testing::ValuesIn(runnable_isas(true)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) {
                           return std::string(SgemmIsaTest::isa_name_local(i.param));
                         });

// ---- op-level fast paths: the kernel create() picks for config.isa vs kScalar ----



class FastOpTest : public SgemmIsaTest {
 protected:
  void SetUp() override {
    SgemmIsaTest::SetUp();
    if (GetParam() == IsaLevel::kScalar) GTEST_SKIP() << "kScalar selects the reference kernels";
  }
  void compare(OpHarness& h, const char* expect_prefix) {
    std::string ref_name, fast_name;
    const auto want = h.run(IsaLevel::kScalar, 1, &ref_name);
    const auto got = h.run(GetParam(), 2, &fast_name);
    ASSERT_EQ(got.size(), want.size());
    EXPECT_EQ(fast_name.rfind(expect_prefix, 0), 0u) << fast_name;
    EXPECT_NE(fast_name, ref_name);
    EXPECT_GE(cosine(got, want), 0.99999);
    double max_err = 0;
    for (size_t i = 0; i < got.size(); ++i) max_err = std::max(max_err, std::fabs(double(got[i]) - want[i]));
    EXPECT_LT(max_err, 1e-3);
  }
};

TEST_P(FastOpTest, Conv1x1WithResidualAndEveryActivation) {
  std::mt19937 rng(11);
  for (const char* act : {"", "relu", "clip", "hardswish"}) {
    // 16x17 goes through the usual GEMM, 7x9 through the pixel-major one.
    for (const int64_t hh : {16, 7}) {
      OpHarness h;
      h.node.op = OpType::kConv;
      if (std::string(act).size()) h.node.set_attr_string("activation", act);
      if (std::string(act) == "clip") {
        h.node.set_attr_float("clip_min", -0.25f);
        h.node.set_attr_float("clip_max", 0.5f);
      }
      const int64_t n = 2, c = 37, oc = 21, ww = hh + 1;
      h.add(Shape{n, c, hh, ww}, randv(static_cast<size_t>(n * c * hh * ww), rng), false);
      h.add(Shape{oc, c, 1, 1}, randv(static_cast<size_t>(oc * c), rng), true);
      h.add(Shape{oc}, randv(static_cast<size_t>(oc), rng), true);
      h.add(Shape{n, oc, hh, ww}, randv(static_cast<size_t>(n * oc * hh * ww), rng), false);
      compare(h, hh == 16 ? "conv_f32_1x1__" : "conv_f32_pixmajor__");
    }
  }
}

TEST_P(FastOpTest, MatMulConstantB) {
  std::mt19937 rng(13);
  OpHarness h;
  h.node.op = OpType::kMatMul;
  h.add(Shape{2, 29, 67}, randv(2 * 29 * 67, rng), false);
  h.add(Shape{67, 50}, randv(67 * 50, rng), true);
  compare(h, "matmul_f32__");
}

// The bias the importer folds in (fuse_matmul_bias) goes into the packed
// GEMM's store: against the scalar MatMul + bias, and against the packed
// MatMul without it plus the same bias added afterwards, bit for bit (the
// fused form must round as the MatMul + Add it replaced).
TEST_P(FastOpTest, MatMulConstantBWithBias) {
  std::mt19937 rng(16);
  const std::vector<float> a = randv(2 * 29 * 67, rng), b = randv(67 * 50, rng), bias = randv(50, rng);
  OpHarness h;
  h.node.op = OpType::kMatMul;
  h.add(Shape{2, 29, 67}, a, false);
  h.add(Shape{67, 50}, b, true);
  h.add(Shape{50}, bias, true);
  compare(h, "matmul_f32__");
  OpHarness plain;
  plain.node.op = OpType::kMatMul;
  plain.add(Shape{2, 29, 67}, a, false);
  plain.add(Shape{67, 50}, b, true);
  std::string name;
  std::vector<float> want = plain.run(GetParam(), 2, &name);
  for (size_t i = 0; i < want.size(); ++i) want[i] += bias[i % 50];
  const std::vector<float> got = h.run(GetParam(), 2, &name);
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << "at " << i;
}

// A constant 2-D A shared by a batch of B (the PSP head's pooling matrices),
// with tiny and tile-crossing M / N and a batch that does not split evenly.
TEST_P(FastOpTest, MatMulConstantAOverABatch) {
  std::mt19937 rng(15);
  // Items narrower than a panel fold the batch into N (6 x 6 PSP bins, odd
  // widths and heights); wider ones run one GEMM per item.
  const std::pair<Shape, Shape> cases[] = {{{6, 30}, {1, 37, 30, 6}}, {{13, 9}, {5, 9, 50}}, {{1, 4}, {3, 4, 1}},
                                           {{6, 30}, {1, 2048, 30, 6}}, {{7, 41}, {2, 3, 41, 5}},
                                           {{9, 5}, {4, 5, 47}}};
  for (const auto& [as, bs] : cases) {
    SCOPED_TRACE(as.to_string() + " x " + bs.to_string());
    OpHarness h;
    h.node.op = OpType::kMatMul;
    h.add(as, randv(static_cast<size_t>(as.numel()), rng), true);
    h.add(bs, randv(static_cast<size_t>(bs.numel()), rng), false);
    const bool folded = bs[bs.rank - 1] < sgemm_ukernel(GetParam()).nr;
    compare(h, folded ? "matmul_f32_const_a_folded__" : "matmul_f32_const_a__");
  }
}

TEST_P(FastOpTest, GemmConstantBTransposesAlphaBeta) {
  std::mt19937 rng(14);
  for (int variant = 0; variant < 4; ++variant) {
    OpHarness h;
    h.node.op = OpType::kGemm;
    const bool ta = (variant & 1) != 0, tb = (variant & 2) != 0;
    const int64_t m = 13, k = 70, n = 33;
    h.node.set_attr_int("transA", ta);
    h.node.set_attr_int("transB", tb);
    h.node.set_attr_float("alpha", 0.5f);
    h.node.set_attr_float("beta", variant == 3 ? 1.f : 2.f);
    h.add(ta ? Shape{k, m} : Shape{m, k}, randv(static_cast<size_t>(m * k), rng), false);
    h.add(tb ? Shape{n, k} : Shape{k, n}, randv(static_cast<size_t>(k * n), rng), true);
    if (variant == 3)
      h.add(Shape{m, n}, randv(static_cast<size_t>(m * n), rng), false);  // full C, beta 1: residual
    else
      h.add(Shape{n}, randv(static_cast<size_t>(n), rng), true);  // bias row, beta 2
    compare(h, "gemm_f32__");
  }
}

// A CPU with no SIMD set has nothing to compare here.
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(FastOpTest);
INSTANTIATE_TEST_SUITE_P(AllIsas, FastOpTest, ::testing::ValuesIn(runnable_isas(false)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) {
                           return std::string(SgemmIsaTest::isa_name_local(i.param));
                         });

}  // namespace
}  // namespace synet
