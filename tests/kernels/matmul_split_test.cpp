// MatMul's split outputs (attribute `split`: column windows of the product,
// one per output): on every kernel set, bit for bit the windows of the same
// MatMul without split, whether the packed kernel stores them from its tiles
// (widths that are whole NR panels) or copies them out of the whole product
// (any other widths); and the driver's column windows (sgemm_run_windows)
// against sgemm_run. Plus the op's shape errors.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "common/sgemm.h"
#include "kernel_test_util.h"
#include "thread_pool.h"

namespace synet::test {
namespace {

struct SplitRun {
  std::vector<std::vector<float>> outs;
  std::string kernel;
  bool ok = false;
};

std::vector<float> rand_floats(size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

// MatMul(A, B [k, n] constant, bias [n]) with `split` (empty: one output),
// run on `isa` with `threads`.
SplitRun run_matmul(IsaLevel isa, int threads, const std::vector<float>& a, const Shape& as,
                    const std::vector<float>& b, int64_t k, int64_t n, const std::vector<float>* bias,
                    const std::vector<int64_t>& split) {
  OpHarness h;
  h.node.op = OpType::kMatMul;
  if (!split.empty()) h.node.set_attr_ints("split", split);
  h.num_outputs = split.empty() ? 1 : split.size();
  h.add(as, a, false);
  h.add(Shape{k, n}, b, true);
  if (bias != nullptr) h.add(Shape{n}, *bias, true);
  SplitRun r;
  r.outs = h.run_all(isa, threads, &r.kernel, &r.ok);
  return r;
}

class MatMulSplit : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(MatMulSplit, OutputsAreTheWindowsOfTheProduct) {
  const IsaLevel isa = GetParam();
  const int nr = sgemm_ukernel(isa).nr;
  std::mt19937 rng(77);
  // Whole NR panels but the last (stored from the tiles), then widths that
  // cut panels (copied out of the whole product), then a ViT-like split.
  const std::vector<std::vector<int64_t>> splits = {
      {2 * nr, nr, 29}, {50, 30, 21}, {nr + 1, nr - 1}, {96, 96, 96}, {1, 1, 1, 5}};
  for (const auto& split : splits) {
    int64_t n = 0;
    for (int64_t w : split) n += w;
    const int64_t batch = 2, m = 19, k = 70;
    const auto a = rand_floats(static_cast<size_t>(batch * m * k), rng);
    const auto b = rand_floats(static_cast<size_t>(k * n), rng);
    const auto bias = rand_floats(static_cast<size_t>(n), rng);
    for (const bool with_bias : {false, true}) {
      const std::vector<float>* bp = with_bias ? &bias : nullptr;
      const SplitRun whole = run_matmul(isa, 2, a, Shape{batch, m, k}, b, k, n, bp, {});
      ASSERT_TRUE(whole.ok);
      for (const int threads : {1, 2}) {
        const SplitRun got = run_matmul(isa, threads, a, Shape{batch, m, k}, b, k, n, bp, split);
        ASSERT_TRUE(got.ok) << "n=" << n;
        EXPECT_EQ(got.kernel, whole.kernel);
        int64_t col0 = 0;
        for (size_t w = 0; w < split.size(); ++w) {
          const std::vector<float>& y = got.outs[w];
          ASSERT_EQ(static_cast<int64_t>(y.size()), batch * m * split[w]);
          for (int64_t r = 0; r < batch * m; ++r)
            for (int64_t j = 0; j < split[w]; ++j) {
              const float want = whole.outs[0][static_cast<size_t>(r * n + col0 + j)];
              const float have = y[static_cast<size_t>(r * split[w] + j)];
              ASSERT_EQ(std::memcmp(&want, &have, sizeof(float)), 0)
                  << isa_name(isa) << " window " << w << " of " << split.size() << " row " << r << " col " << j
                  << " threads " << threads << " bias " << with_bias << ": " << have << " vs " << want;
            }
          col0 += split[w];
        }
      }
    }
  }
}

// The driver alone: windows with row strides wider than the window, against
// the whole product; and what sgemm_windows_fit refuses.
TEST_P(MatMulSplit, DriverColumnWindows) {
  const IsaLevel isa = GetParam();
  // Window edges at multiples of 96: whole panels for every set's NR (48 and
  // 32 on AVX-512, 16 on AVX2, 12 on NEON, the reference's).
  const int64_t m = 37, k = 300, n = 96 + 192 + 103;
  const SgemmPlan p = sgemm_plan_linear(isa, nullptr, m, n, k, 2);
  ASSERT_EQ(96 % p.uk.nr, 0) << p.uk.name;
  std::mt19937 rng(5);
  const auto a = rand_floats(static_cast<size_t>(m * k), rng);
  const auto b = rand_floats(static_cast<size_t>(k * n), rng);
  const auto bias = rand_floats(static_cast<size_t>(n), rng);
  AlignedFloats pb(p.packed_b_floats());
  sgemm_pack_b(p, b.data(), n, false, 1.f, pb.data());
  SgemmEpilogue ep;
  ep.col_bias = bias.data();
  ep.act = ConvActivation::kRelu;
  Scratch scratch(p.scratch_bytes());
  ThreadPool pool(2);
  std::vector<float> whole(static_cast<size_t>(m * n));
  sgemm_run(p, {a.data(), k, false, false}, {pb.data(), 0, false, true}, whole.data(), n, ep, scratch.get(), &pool);
  const int64_t widths[] = {96, 192, 103};
  SgemmColumnWindows w;
  w.count = 3;
  std::vector<std::vector<float>> bufs(3);
  for (int i = 0; i < 3; ++i) {
    w.col0[i + 1] = w.col0[i] + widths[i];
    w.ld[i] = widths[i] + 3;  // padded rows: only the window's columns are written
    bufs[static_cast<size_t>(i)].assign(static_cast<size_t>(m * w.ld[i]), -7.f);
    w.data[i] = bufs[static_cast<size_t>(i)].data();
  }
  ASSERT_TRUE(sgemm_windows_fit(p, w));
  sgemm_run_windows(p, {a.data(), k, false, false}, {pb.data(), 0, false, true}, w, ep, scratch.get(), &pool);
  for (int i = 0; i < 3; ++i)
    for (int64_t r = 0; r < m; ++r)
      for (int64_t j = 0; j < w.ld[i]; ++j) {
        const float have = bufs[static_cast<size_t>(i)][static_cast<size_t>(r * w.ld[i] + j)];
        const float want = j < widths[i] ? whole[static_cast<size_t>(r * n + w.col0[i] + j)] : -7.f;
        ASSERT_EQ(have, want) << "window " << i << " row " << r << " col " << j;
      }
  SgemmColumnWindows bad = w;
  bad.col0[1] = p.uk.nr + 1;  // a tile would straddle windows 0 and 1
  EXPECT_FALSE(sgemm_windows_fit(p, bad));
  bad = w;
  bad.col0[3] = n - 1;  // does not end at N
  EXPECT_FALSE(sgemm_windows_fit(p, bad));
  bad = w;
  bad.ld[2] = widths[2] - 1;  // rows overlap
  EXPECT_FALSE(sgemm_windows_fit(p, bad));
  bad.count = 0;
  EXPECT_FALSE(sgemm_windows_fit(p, bad));
}

// Shape errors name the problem: widths that do not sum to N, a count that
// is not the outputs', more than one output without split.
TEST(MatMulSplitErrors, RejectsInconsistentSplits) {
  std::mt19937 rng(9);
  const auto a = rand_floats(4 * 6, rng), b = rand_floats(6 * 10, rng);
  EXPECT_FALSE(run_matmul(IsaLevel::kScalar, 1, a, Shape{4, 6}, b, 6, 10, nullptr, {4, 5}).ok);   // sums to 9
  EXPECT_FALSE(run_matmul(IsaLevel::kScalar, 1, a, Shape{4, 6}, b, 6, 10, nullptr, {10}).ok);     // one output
  EXPECT_FALSE(run_matmul(IsaLevel::kScalar, 1, a, Shape{4, 6}, b, 6, 10, nullptr, {0, 10}).ok);  // empty window
  EXPECT_TRUE(run_matmul(IsaLevel::kScalar, 1, a, Shape{4, 6}, b, 6, 10, nullptr, {3, 7}).ok);
}

INSTANTIATE_TEST_SUITE_P(AllIsas, MatMulSplit, ::testing::ValuesIn(runnable_isas(true)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_name(i.param)); });

}  // namespace
}  // namespace synet::test
