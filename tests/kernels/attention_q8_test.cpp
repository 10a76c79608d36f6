// Attention with INT8 scores (kernels/common/attention_q8.*) against
// attention_q8_ref for every INT8 micro-kernel this CPU runs (each kernel
// set, with and without its dot-product instruction): random shapes with
// query-block, key-panel and head-width tails (D not a multiple of 4), both
// K layouts, zero points across the range; 1 vs 3 threads bit-identical;
// scratch that does not grow with S_q; and the accuracy against FP32
// attention on a ViT-B head, which the reference alone cannot vouch for.
//
// Tolerance vs the reference: |kernel - ref| <= 1e-5 · (1 + |ref|). The int32
// score sums are exact in both; the kernel then multiplies by the score scale
// · log2(e) and uses a ~2-ulp exp2 polynomial, the reference std::exp, and the
// P·V sums run in another order (the FP32 kernel's tolerance, same reasons).
#include "common/attention_q8.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/attention.h"
#include "kernel_test_util.h"
#include "qkernel_variants.h"
#include "ref/attention_ref.h"
#include "ref/quantize_ref.h"
#include "thread_pool.h"

namespace synet {

namespace {

using namespace test;  // NOLINT(google-build-using-namespace): qkernel_variants,
                       // randv, cosine

struct Problem {
  AttentionParams p;
  AttentionQ8Quant qq;
  std::vector<float> q, k, v;
};

// Q in [q_lo, q_hi], K and V in [-1, 1]; the quantization covers the values
// (Q asymmetric with its zero point, K symmetric), as calibration would.
Problem make_problem(int64_t batch, int64_t s_q, int64_t s_k, int64_t d, int64_t d_v, bool kt, float q_lo, float q_hi,
                     std::mt19937& rng) {
  Problem pr;
  pr.p.batch = batch;
  pr.p.s_q = s_q;
  pr.p.s_k = s_k;
  pr.p.d = d;
  pr.p.d_v = d_v;
  pr.p.scale = 1.f / std::sqrt(static_cast<float>(std::max<int64_t>(d, 1)));
  pr.p.k_transposed = kt;
  pr.q = randv(static_cast<size_t>(batch * s_q * d), rng, q_lo, q_hi);
  pr.k = randv(static_cast<size_t>(batch * s_k * d), rng);
  pr.v = randv(static_cast<size_t>(batch * s_k * d_v), rng);
  const float lo = std::min(q_lo, 0.f), hi = std::max(q_hi, 0.f);
  pr.qq.q_scale = (hi - lo) / 255.f;
  pr.qq.q_zero_point = static_cast<int32_t>(std::nearbyint(-lo / pr.qq.q_scale));
  pr.qq.k_scale = 1.f / 127.f;
  return pr;
}

std::vector<float> run_ref(const Problem& pr) {
  std::vector<float> y(static_cast<size_t>(pr.p.batch * pr.p.s_q * pr.p.d_v), std::nanf(""));
  AlignedScratch scratch(attention_q8_ref_scratch_bytes(pr.p, 1));
  attention_q8_ref(pr.p, pr.qq, pr.q.data(), pr.k.data(), pr.v.data(), y.data(), scratch.get(), 1, nullptr);
  return y;
}

std::vector<float> run_q8(const QVariant& var, const Problem& pr, int threads, ThreadPool* pool) {
  const AttentionQ8Plan plan = attention_q8_plan(var.isa, &cpu_features(), pr.p, pr.qq, threads, var.allow_dot);
  AlignedScratch scratch(plan.scratch_bytes());
  std::vector<float> y(static_cast<size_t>(pr.p.batch * pr.p.s_q * pr.p.d_v), std::nanf(""));
  attention_q8_run(plan, pr.q.data(), pr.k.data(), pr.v.data(), y.data(), scratch.get(), pool);
  return y;
}

void expect_close(const std::vector<float>& got, const std::vector<float>& want, const std::string& what) {
  ASSERT_EQ(got.size(), want.size()) << what;
  for (size_t i = 0; i < got.size(); ++i)
    ASSERT_LE(std::fabs(got[i] - want[i]), 1e-5f * (1.f + std::fabs(want[i])))
        << what << " at " << i << ": " << got[i] << " vs " << want[i];
}

TEST(AttentionQ8, RandomShapesBothLayoutsMatchTheReference) {
  for (const QVariant& var : qkernel_variants()) {
    SCOPED_TRACE(var.name + " (" + ::testing::PrintToString(var.isa) + ")");
    std::mt19937 rng(71);
    std::uniform_int_distribution<int64_t> sq(1, 110), sk(1, 150), dd(1, 70), dv(1, 70);
    for (int rep = 0; rep < 24; ++rep) {
      const int64_t batch = 1 + rep % 3, s_q = sq(rng), s_k = sk(rng), d = dd(rng), d_v = dv(rng);
      const bool kt = rep % 2 == 1;
      // Q one-sided (zero point 0) or straddling 0 (zero point inside the
      // range).
      const float q_lo = rep % 3 == 0 ? 0.f : -0.3f - 0.1f * static_cast<float>(rep % 5), q_hi = 1.5f;
      const Problem pr = make_problem(batch, s_q, s_k, d, d_v, kt, q_lo, q_hi, rng);
      const std::string what = var.name + " b" + std::to_string(batch) + " s_q " + std::to_string(s_q) + " s_k " +
                               std::to_string(s_k) + " d " + std::to_string(d) + " d_v " + std::to_string(d_v) +
                               (kt ? " Kt" : " K") + " zp " + std::to_string(pr.qq.q_zero_point);
      expect_close(run_q8(var, pr, 1, nullptr), run_ref(pr), what);
    }
  }
}

// Token-major operands (heads > 1) address the same values, so reference
// and kernels give bit for bit what head-major operands give.
TEST(AttentionQ8, TokenMajorOperandsMatchHeadMajorBitForBit) {
  for (const QVariant& var : qkernel_variants()) {
    SCOPED_TRACE(var.name + " (" + ::testing::PrintToString(var.isa) + ")");
    std::mt19937 rng(13);
    ThreadPool pool(3);
    const int64_t n = 2, heads = 3, s_q = 37, s_k = 41, d = 19, d_v = 10;
    const Problem hm = make_problem(n * heads, s_q, s_k, d, d_v, false, -0.4f, 1.2f, rng);
    Problem tm = hm;
    tm.p.heads = heads;
    tm.q = to_token_major(hm.q, heads, s_q, d);
    tm.k = to_token_major(hm.k, heads, s_k, d);
    tm.v = to_token_major(hm.v, heads, s_k, d_v);
    const std::vector<float> ref_hm = run_ref(hm), q8_hm = run_q8(var, hm, 3, &pool);
    const std::vector<float> ref_tm = to_token_major(run_ref(tm), heads, s_q, d_v, true);
    const std::vector<float> q8_tm = to_token_major(run_q8(var, tm, 3, &pool), heads, s_q, d_v, true);
    ASSERT_EQ(ref_hm.size(), ref_tm.size());
    for (size_t i = 0; i < ref_hm.size(); ++i) {
      ASSERT_EQ(ref_hm[i], ref_tm[i]) << "reference at " << i;
      ASSERT_EQ(q8_hm[i], q8_tm[i]) << "kernel at " << i;
    }
  }
}

TEST(AttentionQ8, BitIdenticalAcrossThreadCounts) {
  for (const QVariant& var : qkernel_variants()) {
    SCOPED_TRACE(var.name + " (" + ::testing::PrintToString(var.isa) + ")");
    std::mt19937 rng(5);
    ThreadPool pool(3);
    const Problem pr = make_problem(3, 101, 97, 64, 40, false, -0.5f, 1.f, rng);
    const std::vector<float> one = run_q8(var, pr, 1, nullptr);
    const std::vector<float> three = run_q8(var, pr, 3, &pool);
    ASSERT_EQ(one.size(), three.size());
    for (size_t i = 0; i < one.size(); ++i) ASSERT_EQ(one[i], three[i]) << "at " << i;
  }
}

// What the INT8 scores mean: FP32 attention over the dequantized operands
// (Q' = (q8 - zp) · q_scale, K' = k8 · k_scale), which is how a QDQ model
// reads them. On a ViT-B/16 layer's 12 heads (197 tokens, D = 64) with a
// peaked softmax the kernel must match that within 2e-5 · (1 + |y|) (float
// rounding of the score scale and of P·V), and stay close to FP32 attention
// on the raw operands: cosine 0.99993 measured on these random operands,
// asserted >= 0.9999. A K scale off by 2 misses the first check by orders
// of magnitude, so it can fail.
TEST(AttentionQ8, MeansFp32AttentionOverTheDequantizedOperands) {
  std::mt19937 rng(9);
  Problem pr = make_problem(12, 197, 197, 64, 64, false, -2.f, 3.f, rng);
  for (float& x : pr.k) x *= 2.5f;
  pr.qq.k_scale = 2.5f / 127.f;
  pr.p.scale = 0.25f;  // scores over about ±10
  auto fp32_attention = [&](const std::vector<float>& q, const std::vector<float>& k) {
    std::vector<float> y(static_cast<size_t>(pr.p.batch * pr.p.s_q * pr.p.d_v));
    std::vector<float> s(attention_ref_scratch_floats(pr.p, 1));
    attention_f32_ref(pr.p, q.data(), k.data(), pr.v.data(), y.data(), s.data(), 1, nullptr);
    return y;
  };
  auto dequantized = [&](const AttentionQ8Quant& qq) {
    std::vector<float> q(pr.q.size()), k(pr.k.size());
    for (size_t i = 0; i < q.size(); ++i)
      q[i] = (quantize_level(pr.q[i], qq.q_scale, qq.q_zero_point, 0.f, 255.f) - static_cast<float>(qq.q_zero_point)) *
             qq.q_scale;
    for (size_t i = 0; i < k.size(); ++i)
      k[i] = static_cast<float>(attention_q8_quantize_k(pr.k[i], qq.k_scale)) * qq.k_scale;
    return fp32_attention(q, k);
  };
  const std::vector<float> want = dequantized(pr.qq), raw = fp32_attention(pr.q, pr.k);
  AttentionQ8Quant off = pr.qq;
  off.k_scale *= 2.f;
  const std::vector<float> want_off = dequantized(off);
  float worst_off = 0.f;
  for (size_t i = 0; i < want.size(); ++i) worst_off = std::max(worst_off, std::fabs(want_off[i] - want[i]));
  EXPECT_GT(worst_off, 1e-2f);  // the other side of the check: a wrong K scale is visible
  for (const QVariant& var : qkernel_variants()) {
    SCOPED_TRACE(var.name + " (" + ::testing::PrintToString(var.isa) + ")");
    const std::vector<float> got = run_q8(var, pr, 1, nullptr);
    for (size_t i = 0; i < got.size(); ++i)
      ASSERT_LE(std::fabs(got[i] - want[i]), 2e-5f * (1.f + std::fabs(want[i]))) << "at " << i;
    EXPECT_GE(cosine(got, raw), 0.9999);
  }
}

TEST(AttentionQ8, ScratchIsPerBlockNotPerScoreMatrix) {
  for (const QVariant& var : qkernel_variants()) {
    SCOPED_TRACE(var.name + " (" + ::testing::PrintToString(var.isa) + ")");
    AttentionParams p;
    p.batch = 12;
    p.s_k = 197;
    p.d = p.d_v = 64;
    const AttentionQ8Quant qq;
    p.s_q = 96;
    const size_t small = attention_q8_plan(var.isa, &cpu_features(), p, qq, 2, var.allow_dot).scratch_bytes();
    p.s_q = 4800;
    const size_t large = attention_q8_plan(var.isa, &cpu_features(), p, qq, 2, var.allow_dot).scratch_bytes();
    EXPECT_EQ(small, large);
    EXPECT_LT(large, size_t{2} * (48 * 208 * 4 + 200 * 1024));  // two slots of one score block + K + GEMM
  }
}

// The reference's INT8 scores are those of its definition: exact int32 sums
// of the quantized operands, times q_scale · k_scale · scale.
TEST(AttentionQ8Ref, ScoresAreTheQuantizedProductAndKStopsAt127) {
  AttentionParams p;
  p.s_q = 1;
  p.s_k = 2;
  p.d = 2;
  p.d_v = 1;
  p.scale = 0.5f;
  AttentionQ8Quant qq;
  qq.q_scale = 0.1f;
  qq.q_zero_point = 10;
  qq.k_scale = 0.01f;
  EXPECT_EQ(attention_q8_quantize_k(-5.f, qq.k_scale),
            -127);  // not -128: symmetric
  EXPECT_EQ(attention_q8_quantize_k(0.034f, qq.k_scale), 3);
  // q8 = (13, 5) -> (3, -5) after the zero point; k8 rows (4, 2) and (-127, 1).
  const std::vector<float> q = {0.3f, -0.5f}, k = {0.04f, 0.02f, -2.f, 0.01f}, v = {1.f, 0.f};
  // S = (3·4 - 5·2, -3·127 - 5) · 0.1 · 0.01 · 0.5 = (2, -386) · 0.0005
  const double s0 = 2 * 0.0005, s1 = -386 * 0.0005;
  const double want = std::exp(s0) / (std::exp(s0) + std::exp(s1));
  std::vector<float> y(1);
  AlignedScratch scratch(attention_q8_ref_scratch_bytes(p, 1));
  attention_q8_ref(p, qq, q.data(), k.data(), v.data(), y.data(), scratch.get(), 1, nullptr);
  EXPECT_NEAR(y[0], want, 1e-6);
}

}  // namespace
}  // namespace synet
