#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

std::vector<double> naive_reduce(OpType op, const Shape& s, const std::vector<float>& x, const std::vector<bool>& red) {
  // Output index of each input element: its kept coordinates in row-major order.
  int64_t out_n = 1;
  for (int d = 0; d < s.rank; ++d)
    if (!red[static_cast<size_t>(d)]) out_n *= s[d];
  const double init = op == OpType::kReduceMax ? -INFINITY : 0.0;
  std::vector<double> acc(static_cast<size_t>(out_n), init);
  std::vector<int64_t> cnt(static_cast<size_t>(out_n), 0);
  for (int64_t i = 0; i < s.numel(); ++i) {
    int64_t rem = i, o = 0, mul = 1;
    for (int d = s.rank - 1; d >= 0; --d) {
      const int64_t c = rem % s[d];
      rem /= s[d];
      if (!red[static_cast<size_t>(d)]) {
        o += c * mul;
        mul *= s[d];
      }
    }
    const double v = x[static_cast<size_t>(i)];
    auto& a = acc[static_cast<size_t>(o)];
    if (op == OpType::kReduceMax) a = std::max(a, v);
    else if (op == OpType::kReduceL2) a += v * v;
    else a += v;
    cnt[static_cast<size_t>(o)]++;
  }
  for (size_t o = 0; o < acc.size(); ++o) {
    if (op == OpType::kReduceMean) acc[o] /= static_cast<double>(cnt[o]);
    if (op == OpType::kReduceL2) acc[o] = std::sqrt(acc[o]);
  }
  return acc;
}

TEST(ComputeReduce, AllKindsAxesKeepdims) {
  const Shape s{2, 3, 4, 5};
  const auto x = testing::random_floats(120, 21);
  const std::vector<std::vector<int64_t>> axes_list = {{1}, {-1}, {0, 2}, {1, -1}, {0, 1, 2, 3}, {2, 3}, {}};
  for (OpType op : {OpType::kReduceMean, OpType::kReduceSum, OpType::kReduceL2, OpType::kReduceMax})
    for (const auto& axes : axes_list)
      for (int keep : {0, 1})
        for (bool as_input : {false, true}) {
          SCOPED_TRACE(::testing::Message() << op_type_name(op) << " axes " << axes.size() << " keep " << keep
                                            << " input " << as_input);
          std::vector<bool> red(4, axes.empty());
          for (int64_t a : axes) red[static_cast<size_t>(a < 0 ? a + 4 : a)] = true;
          Shape want_shape;
          for (int d = 0; d < 4; ++d)
            if (!red[static_cast<size_t>(d)]) want_shape[want_shape.rank++] = s[d];
            else if (keep) want_shape[want_shape.rank++] = 1;
          std::vector<float> y1;
          for (int threads : {1, 3}) {
            OpTest t(op);
            t.input(s, x);
            if (as_input) {
              if (!axes.empty()) t.input_i64({static_cast<int64_t>(axes.size())}, axes);
            } else if (!axes.empty()) {
              t.node().set_attr_ints("axes", axes);
            }
            t.node().set_attr_int("keepdims", keep);
            ASSERT_TRUE(t.run(threads).ok()) << t.infer().to_string();
            ASSERT_EQ(t.out_info().shape, want_shape);
            testing::expect_near_all(t.out(), naive_reduce(op, s, x, red));
            if (threads == 1) y1 = t.out();
            else testing::expect_bit_identical(y1, t.out());
          }
        }
}

TEST(ComputeReduce, NoopWithEmptyAxes) {
  OpTest t(OpType::kReduceSum);
  t.input({2, 2}, {1, 2, 3, 4});
  t.node().set_attr_int("noop_with_empty_axes", 1);
  ASSERT_TRUE(t.run().ok());
  EXPECT_EQ(t.out_info().shape, (Shape{2, 2}));
  testing::expect_near_all(t.out(), {1, 2, 3, 4});
}

TEST(ComputeReduce, HandValues) {
  OpTest t(OpType::kReduceL2);
  t.input({2, 2}, {3, 4, 6, 8});
  t.node().set_attr_ints("axes", {1});
  t.node().set_attr_int("keepdims", 0);
  ASSERT_TRUE(t.run().ok());
  testing::expect_near_all(t.out(), {5, 10});
  OpTest z(OpType::kReduceSum);
  z.input({3, 0}, {});
  z.node().set_attr_ints("axes", {1});
  ASSERT_TRUE(z.run().ok());
  EXPECT_EQ(z.out_info().shape, (Shape{3, 1}));
  testing::expect_near_all(z.out(), {0, 0, 0});
}

TEST(ComputeReduce, Errors) {
  OpTest t(OpType::kReduceMean, "rm");
  t.input_meta(DType::kFloat32, {2, 3});
  t.node().set_attr_ints("axes", {2});
  testing::expect_error(t.infer(), {"rm", "axes", "2"});
  OpTest d(OpType::kReduceMean, "rm");
  d.input_meta(DType::kFloat32, {2, 3});
  d.node().set_attr_ints("axes", {1, -1});
  testing::expect_error(d.infer(), {"rm", "twice"});
  OpTest k(OpType::kReduceMax, "rm");
  k.input_meta(DType::kFloat32, {2, 3});
  k.node().set_attr_int("keepdims", 3);
  testing::expect_error(k.infer(), {"rm", "keepdims", "3"});
  OpTest n(OpType::kReduceSum, "rm");
  n.input_meta(DType::kFloat32, {2, 3}).input_meta(DType::kInt64, {1});
  testing::expect_error(n.infer(), {"rm", "axes", "constant"});
  OpTest u(OpType::kReduceSum, "rm");
  u.input_meta(DType::kFloat32, {2, 3});
  u.node().set_attr_int("select_last_index", 0);
  testing::expect_error(u.infer(), {"rm", "select_last_index"});
}

}  // namespace
}  // namespace synet
