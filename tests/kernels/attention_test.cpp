// Flash attention (kernels/common/attention.*) against attention_f32_ref for
// every kernel set this CPU runs (scalar = the portable 1-lane build of the
// same algorithm): random shapes with query / key / head-width tails, one and
// several key tiles, both K layouts, any scale sign; 1 vs 3 threads must be
// bit-identical; the row maximum moving between key tiles; scratch that does
// not grow with S_q.
//
// Tolerance: |flash - ref| <= 1e-5 · (1 + |ref|) per element. Both sum the
// score dot products in float (in a different order) and the flash kernel's
// exp is a ~2-ulp polynomial; with inputs in [-1, 1] and scale ~ 1/sqrt(D)
// the observed error is a few 1e-7.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "common/attention.h"
#include "ref/attention_ref.h"
#include "kernel_test_util.h"
#include "thread_pool.h"

namespace synet {

namespace {

using namespace test;  // NOLINT(google-build-using-namespace): cpu_runs, randv

std::vector<IsaLevel> runnable_isas() { return test::runnable_isas(true); }

struct Problem {
  AttentionParams p;
  std::vector<float> q, k, v;
};

Problem make_problem(int64_t batch, int64_t s_q, int64_t s_k, int64_t d, int64_t d_v, float scale, bool kt,
                     std::mt19937& rng) {
  Problem pr;
  pr.p.batch = batch;
  pr.p.s_q = s_q;
  pr.p.s_k = s_k;
  pr.p.d = d;
  pr.p.d_v = d_v;
  pr.p.scale = scale;
  pr.p.k_transposed = kt;
  pr.q = randv(static_cast<size_t>(batch * s_q * d), rng);
  pr.k = randv(static_cast<size_t>(batch * s_k * d), rng);
  pr.v = randv(static_cast<size_t>(batch * s_k * d_v), rng);
  return pr;
}

std::vector<float> run_ref(const Problem& pr) {
  std::vector<float> y(static_cast<size_t>(pr.p.batch * pr.p.s_q * pr.p.d_v), std::nanf(""));
  std::vector<float> s(attention_ref_scratch_floats(pr.p, 1));
  attention_f32_ref(pr.p, pr.q.data(), pr.k.data(), pr.v.data(), y.data(), s.data(), 1, nullptr);
  return y;
}

std::vector<float> run_flash(IsaLevel isa, const Problem& pr, int threads, ThreadPool* pool) {
  const AttentionPlan plan = attention_plan(attention_ukernel(isa), pr.p, threads);
  AlignedScratch scratch(plan.scratch_bytes());
  std::vector<float> y(static_cast<size_t>(pr.p.batch * pr.p.s_q * pr.p.d_v), std::nanf(""));
  attention_run(plan, pr.q.data(), pr.k.data(), pr.v.data(), y.data(), scratch.get(), pool);
  return y;
}

std::string describe(const AttentionParams& p) {
  return "batch=" + std::to_string(p.batch) + " s_q=" + std::to_string(p.s_q) + " s_k=" + std::to_string(p.s_k) +
         " d=" + std::to_string(p.d) + " d_v=" + std::to_string(p.d_v) + " scale=" + std::to_string(p.scale) +
         " kt=" + std::to_string(p.k_transposed);
}

// Returns the largest |got - want| / (1 + |want|) so callers can report it.
double expect_close(const std::vector<float>& got, const std::vector<float>& want, const std::string& what) {
  EXPECT_EQ(got.size(), want.size());
  double worst = 0;
  size_t bad = 0;
  for (size_t i = 0; i < want.size() && i < got.size(); ++i) {
    const double err = std::fabs(static_cast<double>(got[i]) - want[i]) / (1.0 + std::fabs(want[i]));
    if (!(err <= 1e-5)) {  // also catches NaN: an unwritten output
      if (bad++ < 3) ADD_FAILURE() << what << ": element " << i << " got " << got[i] << " want " << want[i];
    } else {
      worst = std::max(worst, err);
    }
  }
  EXPECT_EQ(bad, 0u) << what;
  return worst;
}

class AttentionIsaTest : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(AttentionIsaTest, RandomShapesBothLayoutsBitIdenticalAcrossThreads) {
  std::mt19937 rng(4321 + static_cast<unsigned>(GetParam()));
  const int64_t s_qs[] = {1, 2, 5, 6, 7, 13, 64, 197};
  const int64_t s_ks[] = {1, 2, 15, 16, 17, 63, 64, 65, 127, 128, 129, 197, 300};
  const int64_t ds[] = {1, 3, 8, 63, 64, 80};
  const int64_t dvs[] = {1, 5, 17, 63, 64, 80};
  std::uniform_int_distribution<size_t> pick(0, 1000);
  ThreadPool pool(3);
  double worst = 0;
  for (int iter = 0; iter < 60; ++iter) {
    const int64_t s_q = s_qs[pick(rng) % std::size(s_qs)], s_k = s_ks[pick(rng) % std::size(s_ks)];
    const int64_t d = ds[pick(rng) % std::size(ds)], d_v = dvs[pick(rng) % std::size(dvs)];
    const int64_t batch = 1 + static_cast<int64_t>(pick(rng) % 4);
    const float signs[] = {1.f, 1.f, 1.f, -1.f};
    const float scale = signs[iter % 4] * static_cast<float>(0.5 + (pick(rng) % 100) / 66.0) /
                        std::sqrt(static_cast<float>(d));
    const Problem pr = make_problem(batch, s_q, s_k, d, d_v, scale, iter % 2 == 1, rng);
    const std::string what = describe(pr.p);
    const auto want = run_ref(pr);
    const auto one = run_flash(GetParam(), pr, 1, nullptr);
    worst = std::max(worst, expect_close(one, want, what));
    const auto three = run_flash(GetParam(), pr, 3, &pool);
    EXPECT_EQ(0, std::memcmp(one.data(), three.data(), one.size() * sizeof(float))) << "threads changed bits: "
                                                                                    << what;
  }
  RecordProperty("worst_relative_error", std::to_string(worst));
}

TEST_P(AttentionIsaTest, VitShapeAndTileEdges) {
  std::mt19937 rng(11);
  ThreadPool pool(2);
  const int tile = attention_ukernel(GetParam()).key_tile, chunk = attention_ukernel(GetParam()).key_chunk;
  const int rows = attention_ukernel(GetParam()).rows;
  // ViT-B/16: 12 heads, 197 tokens, head width 64.
  {
    const Problem pr = make_problem(12, 197, 197, 64, 64, 0.125f, false, rng);
    expect_close(run_flash(GetParam(), pr, 2, &pool), run_ref(pr), "vit_b16");
  }
  // Keys around one chunk and one tile; queries around one row block.
  for (int64_t s_k : {int64_t{chunk} - 1, int64_t{chunk}, int64_t{chunk} + 1, int64_t{tile} - 1, int64_t{tile},
                      int64_t{tile} + 1, int64_t{2 * tile} + 3})
    for (int64_t s_q : {int64_t{rows} - 1, int64_t{rows}, int64_t{rows} + 1}) {
      if (s_k < 1 || s_q < 1) continue;
      const Problem pr = make_problem(2, s_q, s_k, 16, 24, 0.25f, s_k % 2 == 0, rng);
      expect_close(run_flash(GetParam(), pr, 2, &pool), run_ref(pr), describe(pr.p));
    }
}

// Keys grow in magnitude, so each later tile holds a new row maximum and the
// accumulated output must be rescaled; a large scale makes the softmax peaky
// (exp underflows for most keys) and catches a missing max subtraction.
TEST_P(AttentionIsaTest, MaximumMovesBetweenTiles) {
  std::mt19937 rng(3);
  for (float scale : {1.f, 8.f, 30.f}) {
    Problem pr = make_problem(3, 9, 450, 8, 16, scale, false, rng);
    for (int64_t b = 0; b < pr.p.batch; ++b)
      for (int64_t j = 0; j < pr.p.s_k; ++j)
        for (int64_t dd = 0; dd < pr.p.d; ++dd)
          pr.k[static_cast<size_t>((b * pr.p.s_k + j) * pr.p.d + dd)] *= static_cast<float>(j + 1) / 64.f;
    for (float& x : pr.q) x = std::fabs(x);
    for (float& x : pr.k) x = std::fabs(x);
    expect_close(run_flash(GetParam(), pr, 1, nullptr), run_ref(pr), "growing keys, scale " + std::to_string(scale));
  }
}

TEST_P(AttentionIsaTest, ZeroWidthHeadsAndEmptyBatches) {
  std::mt19937 rng(8);
  // D = 0: every score is 0, so each output row is the mean of the V rows.
  {
    const Problem pr = make_problem(2, 3, 5, 0, 4, 1.f, false, rng);
    expect_close(run_flash(GetParam(), pr, 1, nullptr), run_ref(pr), "d=0");
  }
  for (const auto& [batch, s_q, d_v] : {std::tuple<int64_t, int64_t, int64_t>{0, 3, 4}, {2, 0, 4}, {2, 3, 0}}) {
    // Nothing to write; the kernel must not touch Y (here nullptr) or fault.
    const Problem pr = make_problem(batch, s_q, 5, 4, d_v, 1.f, false, rng);
    EXPECT_TRUE(run_flash(GetParam(), pr, 2, nullptr).empty());
  }
}

// Token-major operands (heads > 1, the layout before the head split) give
// bit for bit what the head-major ones give, in the reference and in the
// kernel: only the addressing differs. Sequences n > 1 and head widths with
// tails (D = 3, D_v = 17) check the per-sequence and per-head offsets.
TEST_P(AttentionIsaTest, TokenMajorOperandsMatchHeadMajorBitForBit) {
  std::mt19937 rng(77);
  ThreadPool pool(3);
  struct Case {
    int64_t n, heads, s_q, s_k, d, d_v;
  };
  for (const Case& c : {Case{1, 12, 197, 197, 64, 64}, Case{2, 3, 7, 130, 3, 17}, Case{3, 2, 17, 5, 16, 8}}) {
    const Problem hm = make_problem(c.n * c.heads, c.s_q, c.s_k, c.d, c.d_v, 0.3f, false, rng);
    Problem tm = hm;
    tm.p.heads = c.heads;
    tm.q = to_token_major(hm.q, c.heads, c.s_q, c.d);
    tm.k = to_token_major(hm.k, c.heads, c.s_k, c.d);
    tm.v = to_token_major(hm.v, c.heads, c.s_k, c.d_v);
    const std::string what = describe(tm.p) + " heads=" + std::to_string(c.heads);
    const auto ref_hm = run_ref(hm), flash_hm = run_flash(GetParam(), hm, 3, &pool);
    const auto ref_tm = to_token_major(run_ref(tm), c.heads, c.s_q, c.d_v, true);
    const auto flash_tm = to_token_major(run_flash(GetParam(), tm, 3, &pool), c.heads, c.s_q, c.d_v, true);
    EXPECT_EQ(0, std::memcmp(ref_hm.data(), ref_tm.data(), ref_hm.size() * sizeof(float))) << "reference: " << what;
    EXPECT_EQ(0, std::memcmp(flash_hm.data(), flash_tm.data(), flash_hm.size() * sizeof(float))) << "kernel: " << what;
    expect_close(flash_tm, ref_hm, what);
  }
}

TEST_P(AttentionIsaTest, ScratchIsPerTileNotPerScoreMatrix) {
  AttentionParams p;
  p.batch = 12;
  p.s_k = 2048;
  p.d = 64;
  p.d_v = 64;
  p.s_q = 16;
  const AttentionPlan small = attention_plan(attention_ukernel(GetParam()), p, 2);
  p.s_q = 4096;
  const AttentionPlan big = attention_plan(attention_ukernel(GetParam()), p, 2);
  EXPECT_EQ(small.scratch_bytes(), big.scratch_bytes()) << "scratch must not grow with S_q";
  // Per thread: Kᵀ of one head (the size of K) plus one score tile and one
  // output block; far below one head's S_q x S_k scores (32 MiB here).
  EXPECT_LT(big.scratch_bytes(), size_t{2} * (2048 * 64 + 64 * 1024) * sizeof(float));
  // An empty batch needs nothing, however long and wide its keys would be.
  p.batch = 0;
  p.s_k = int64_t{1} << 30;
  EXPECT_EQ(attention_plan(attention_ukernel(GetParam()), p, 2).scratch_bytes(), 0u);
  EXPECT_EQ(attention_ref_scratch_floats(p, 2), 0u);
}

INSTANTIATE_TEST_SUITE_P(AllIsas, AttentionIsaTest, ::testing::ValuesIn(runnable_isas()),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_name(i.param)); });

// The reference itself against a double-precision evaluation written here.
TEST(AttentionRef, MatchesDoublePrecisionAndIsThreadIndependent) {
  std::mt19937 rng(17);
  for (bool kt : {false, true}) {
    const Problem pr = make_problem(3, 7, 11, 5, 6, 0.7f, kt, rng);
    const AttentionParams& p = pr.p;
    std::vector<float> want;
    for (int64_t b = 0; b < p.batch; ++b)
      for (int64_t i = 0; i < p.s_q; ++i) {
        std::vector<double> s(static_cast<size_t>(p.s_k));
        double mx = -1e300, sum = 0;
        for (int64_t j = 0; j < p.s_k; ++j) {
          double acc = 0;
          for (int64_t dd = 0; dd < p.d; ++dd) {
            const size_t ki = static_cast<size_t>(b * p.s_k * p.d + (kt ? dd * p.s_k + j : j * p.d + dd));
            acc += static_cast<double>(pr.q[static_cast<size_t>((b * p.s_q + i) * p.d + dd)]) * pr.k[ki];
          }
          s[static_cast<size_t>(j)] = acc * p.scale;
          mx = std::max(mx, s[static_cast<size_t>(j)]);
        }
        for (double& x : s) sum += (x = std::exp(x - mx));
        for (int64_t c = 0; c < p.d_v; ++c) {
          double y = 0;
          for (int64_t j = 0; j < p.s_k; ++j)
            y += s[static_cast<size_t>(j)] / sum * pr.v[static_cast<size_t>((b * p.s_k + j) * p.d_v + c)];
          want.push_back(static_cast<float>(y));
        }
      }
    const auto got = run_ref(pr);
    expect_close(got, want, kt ? "ref kt" : "ref");
    ThreadPool pool(3);
    std::vector<float> y3(got.size());
    std::vector<float> s3(attention_ref_scratch_floats(p, 3));
    attention_f32_ref(p, pr.q.data(), pr.k.data(), pr.v.data(), y3.data(), s3.data(), 3, &pool);
    EXPECT_EQ(0, std::memcmp(got.data(), y3.data(), got.size() * sizeof(float)));
  }
}

}  // namespace
}  // namespace synet
