#include <gtest/gtest.h>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

// Reference numpy-style matmul over explicit broadcast of batch dims (rank <= 4 here).
std::vector<double> naive_matmul(const Shape& as, const std::vector<float>& a, const Shape& bs,
                                 const std::vector<float>& b, Shape* out) {
  Shape A = as, B = bs;
  if (as.rank == 1) A = Shape{1, as[0]};
  if (bs.rank == 1) B = Shape{bs[0], 1};
  const int64_t M = A[A.rank - 2], K = A[A.rank - 1], N = B[B.rank - 1];
  const int r = std::max(A.rank, B.rank) - 2;
  std::vector<int64_t> bd(static_cast<size_t>(r)), ad(static_cast<size_t>(r)), bbd(static_cast<size_t>(r));
  for (int i = 0; i < r; ++i) {
    const int ia = i - (r - (A.rank - 2)), ib = i - (r - (B.rank - 2));
    ad[static_cast<size_t>(i)] = ia >= 0 ? A[ia] : 1;
    bbd[static_cast<size_t>(i)] = ib >= 0 ? B[ib] : 1;
    bd[static_cast<size_t>(i)] = std::max(ad[static_cast<size_t>(i)], bbd[static_cast<size_t>(i)]);
  }
  int64_t batch = 1;
  for (auto d : bd) batch *= d;
  std::vector<double> y;
  for (int64_t bi = 0; bi < batch; ++bi) {
    int64_t rem = bi, oa = 0, ob = 0, sa = 1, sb = 1;
    for (int i = r - 1; i >= 0; --i) {
      const int64_t idx = rem % bd[static_cast<size_t>(i)];
      rem /= bd[static_cast<size_t>(i)];
      oa += (ad[static_cast<size_t>(i)] == 1 ? 0 : idx) * sa;
      ob += (bbd[static_cast<size_t>(i)] == 1 ? 0 : idx) * sb;
      sa *= ad[static_cast<size_t>(i)];
      sb *= bbd[static_cast<size_t>(i)];
    }
    for (int64_t m = 0; m < M; ++m)
      for (int64_t n = 0; n < N; ++n) {
        double acc = 0;
        for (int64_t k = 0; k < K; ++k)
          acc += static_cast<double>(a[static_cast<size_t>(oa * M * K + m * K + k)]) *
                 b[static_cast<size_t>(ob * K * N + k * N + n)];
        y.push_back(acc);
      }
  }
  out->rank = 0;
  for (auto d : bd) (*out)[out->rank++] = d;
  if (as.rank != 1) (*out)[out->rank++] = M;
  if (bs.rank != 1) (*out)[out->rank++] = N;
  return y;
}

TEST(ComputeMatMul, BroadcastingAndVectors) {
  const std::pair<Shape, Shape> cases[] = {
      {{3, 4}, {4, 5}},       {{2, 3, 4}, {4, 5}},    {{4}, {4, 5}},          {{3, 4}, {4}},
      {{4}, {4}},             {{2, 1, 3, 4}, {5, 4, 2}}, {{1, 3, 4}, {2, 4, 6}}, {{2, 3, 1, 7}, {3, 7, 5}},
      {{5}, {2, 5, 3}},       {{2, 3, 5}, {5}},
  };
  uint32_t seed = 1;
  for (const auto& [as, bs] : cases) {
    SCOPED_TRACE(as.to_string() + " x " + bs.to_string());
    const auto a = testing::random_floats(static_cast<size_t>(as.numel()), seed++);
    const auto b = testing::random_floats(static_cast<size_t>(bs.numel()), seed++);
    Shape want_shape;
    const auto want = naive_matmul(as, a, bs, b, &want_shape);
    std::vector<float> y1;
    for (int threads : {1, 3}) {
      OpTest t(OpType::kMatMul);
      t.input(as, a).input(bs, b, true);
      ASSERT_TRUE(t.run(threads).ok()) << t.infer().to_string();
      ASSERT_EQ(t.out_info().shape, want_shape);
      testing::expect_near_all(t.out(), want);
      if (threads == 1) y1 = t.out();
      else testing::expect_bit_identical(y1, t.out());
    }
  }
}

TEST(ComputeMatMul, HandValuesAndMacs) {
  OpTest t(OpType::kMatMul);
  t.input({2, 2}, {1, 2, 3, 4}).input({2, 3}, {1, 0, 2, 0, 1, 3});
  ASSERT_TRUE(t.run().ok());
  testing::expect_near_all(t.out(), {1, 2, 8, 3, 4, 18});
  EXPECT_EQ(t.macs(), 2u * 3u * 2u);
}

TEST(ComputeMatMul, Errors) {
  OpTest t(OpType::kMatMul, "mm");
  t.input_meta(DType::kFloat32, {3, 4}).input_meta(DType::kFloat32, {5, 2});
  testing::expect_error(t.infer(), {"mm", "K = 4", "K = 5"});
  OpTest b(OpType::kMatMul, "mm");
  b.input_meta(DType::kFloat32, {2, 3, 4}).input_meta(DType::kFloat32, {3, 4, 2});
  testing::expect_error(b.infer(), {"mm", "broadcast"});
  OpTest s(OpType::kMatMul, "mm");
  s.input_meta(DType::kFloat32, {}).input_meta(DType::kFloat32, {3});
  testing::expect_error(s.infer(), {"mm", "rank"});
}

// The optional third input (a bias the importer folded in) on the reference
// kernel, and the errors a bad one gets.
TEST(ComputeMatMul, BiasInputAddsPerFeature) {
  OpTest t(OpType::kMatMul, "mm");
  t.input({2, 2}, {1, 2, 3, 4}).input({2, 3}, {1, 0, 2, 0, 1, 3}, true).input({3}, {0.5f, -1.f, 2.f}, true);
  ASSERT_TRUE(t.run().ok());
  testing::expect_near_all(t.out(), {1.5, 1, 10, 3.5, 3, 20});
  OpTest bad(OpType::kMatMul, "mm");
  bad.input({2, 2}, {1, 2, 3, 4}).input({2, 3}, {1, 0, 2, 0, 1, 3}, true).input({2}, {0.5f, -1.f}, true);
  testing::expect_error(bad.infer(), {"mm", "bias", "[N] = [3]", "2"});
  OpTest live(OpType::kMatMul, "mm");
  live.input({2, 2}, {1, 2, 3, 4}).input({2, 3}, {1, 0, 2, 0, 1, 3}, true).input({3}, {0.5f, -1.f, 2.f});
  testing::expect_error(live.infer(), {"mm", "bias", "not a constant"});
}

TEST(ComputeGemm, TransposeFlagsAndBroadcastC) {
  const int64_t M = 3, N = 4, K = 5;
  const auto a = testing::random_floats(M * K, 1), b = testing::random_floats(K * N, 2);
  const auto c_full = testing::random_floats(M * N, 3);
  const std::vector<Shape> c_shapes = {{}, {N}, {1, N}, {M, 1}, {M, N}, {1}};
  for (int ta = 0; ta < 2; ++ta)
    for (int tb = 0; tb < 2; ++tb)
      for (size_t ci = 0; ci <= c_shapes.size(); ++ci) {
        SCOPED_TRACE(::testing::Message() << "transA " << ta << " transB " << tb << " c " << ci);
        // Stored operands: transposed copies when the flag is set.
        std::vector<float> as(a.size()), bs(b.size());
        for (int64_t m = 0; m < M; ++m)
          for (int64_t k = 0; k < K; ++k) as[static_cast<size_t>(ta ? k * M + m : m * K + k)] = a[static_cast<size_t>(m * K + k)];
        for (int64_t k = 0; k < K; ++k)
          for (int64_t n = 0; n < N; ++n) bs[static_cast<size_t>(tb ? n * K + k : k * N + n)] = b[static_cast<size_t>(k * N + n)];
        OpTest t(OpType::kGemm);
        t.input(ta ? Shape{K, M} : Shape{M, K}, as).input(tb ? Shape{N, K} : Shape{K, N}, bs, true);
        const bool with_c = ci < c_shapes.size();
        Shape cs;
        if (with_c) {
          cs = c_shapes[ci];
          t.input(cs, std::vector<float>(c_full.begin(), c_full.begin() + cs.numel()), true);
        }
        t.node().set_attr_int("transA", ta);
        t.node().set_attr_int("transB", tb);
        t.node().set_attr_float("alpha", 0.5f);
        t.node().set_attr_float("beta", 2.f);
        ASSERT_TRUE(t.run(2).ok()) << t.infer().to_string();
        ASSERT_EQ(t.out_info().shape, (Shape{M, N}));
        std::vector<double> want;
        for (int64_t m = 0; m < M; ++m)
          for (int64_t n = 0; n < N; ++n) {
            double acc = 0;
            for (int64_t k = 0; k < K; ++k) acc += static_cast<double>(a[static_cast<size_t>(m * K + k)]) * b[static_cast<size_t>(k * N + n)];
            double c = 0;
            if (with_c) {
              const int64_t cm = cs.rank == 2 && cs[0] == M ? m : 0;
              const int64_t cn = (cs.rank == 2 && cs[1] == N) || (cs.rank == 1 && cs[0] == N) ? n : 0;
              const int64_t cols = cs.rank == 2 ? cs[1] : 1;
              c = c_full[static_cast<size_t>(cs.rank == 2 ? cm * cols + cn : cn)];
            }
            want.push_back(0.5 * acc + 2.0 * c);
          }
        testing::expect_near_all(t.out(), want);
      }
}

TEST(ComputeGemm, Errors) {
  OpTest t(OpType::kGemm, "fc");
  t.input_meta(DType::kFloat32, {3, 4}).input_meta(DType::kFloat32, {5, 4});
  testing::expect_error(t.infer(), {"fc", "K = 4", "K = 5"});
  OpTest c(OpType::kGemm, "fc");
  c.input_meta(DType::kFloat32, {3, 4}).input_meta(DType::kFloat32, {4, 5}).input_meta(DType::kFloat32, {3, 2});
  testing::expect_error(c.infer(), {"fc", "C", "3x2"});
  OpTest f(OpType::kGemm, "fc");
  f.input_meta(DType::kFloat32, {3, 4}).input_meta(DType::kFloat32, {4, 5});
  f.node().set_attr_int("transA", 2);
  testing::expect_error(f.infer(), {"fc", "transA", "2"});
  OpTest u(OpType::kGemm, "fc");
  u.input_meta(DType::kFloat32, {3, 4}).input_meta(DType::kFloat32, {4, 5});
  u.node().set_attr_int("broadcast", 1);
  testing::expect_error(u.infer(), {"fc", "broadcast"});
}

}  // namespace
}  // namespace synet
