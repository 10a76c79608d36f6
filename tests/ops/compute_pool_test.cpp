#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "compute_test_util.h"

namespace synet {
namespace {

using testing::OpTest;

std::vector<float> iota(size_t n) {
  std::vector<float> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<float>(i + 1);
  return v;
}

OpTest pool(OpType op, const Shape& s, const std::vector<float>& x, std::vector<int64_t> k, std::vector<int64_t> st,
            std::vector<int64_t> pads, int64_t ceil_mode) {
  OpTest t(op, "pool");
  t.input(s, x);
  t.node().set_attr_ints("kernel_shape", std::move(k));
  t.node().set_attr_ints("strides", std::move(st));
  t.node().set_attr_ints("pads", std::move(pads));
  t.node().set_attr_int("ceil_mode", ceil_mode);
  return t;
}

// Expected values computed with torch.nn.functional (ceil_mode=True).
TEST(ComputePool, AveragePoolCeilModeHandValues) {
  const auto x = iota(25);
  {
    OpTest t = pool(OpType::kAveragePool, {1, 1, 5, 5}, x, {2, 2}, {2, 2}, {1, 1, 1, 1}, 1);
    t.node().set_attr_int("count_include_pad", 1);
    ASSERT_TRUE(t.run().ok());
    EXPECT_EQ(t.out_info().shape, (Shape{1, 1, 3, 3}));
    testing::expect_near_all(t.out(), {0.25, 1.25, 2.25, 4.25, 10, 12, 9.25, 20, 22});
  }
  {
    OpTest t = pool(OpType::kAveragePool, {1, 1, 5, 5}, x, {2, 2}, {2, 2}, {1, 1, 1, 1}, 1);
    ASSERT_TRUE(t.run().ok());
    testing::expect_near_all(t.out(), {1, 2.5, 4.5, 8.5, 10, 12, 18.5, 20, 22});
  }
  {
    // The last column window starts in the input and runs past the padded end.
    OpTest t = pool(OpType::kAveragePool, {1, 1, 7, 6}, iota(42), {3, 3}, {2, 2}, {1, 1, 1, 1}, 1);
    t.node().set_attr_int("count_include_pad", 1);
    ASSERT_TRUE(t.run().ok());
    EXPECT_EQ(t.out_info().shape, (Shape{1, 1, 4, 4}));
    testing::expect_near_all(t.out(), {2, 4, 16.0 / 3, 3, 9, 15, 17, 9, 17, 27, 29, 15, 46.0 / 3, 24, 76.0 / 3, 13});
  }
}

TEST(ComputePool, MaxPoolCeilModeHandValues) {
  OpTest t = pool(OpType::kMaxPool, {1, 1, 5, 5}, iota(25), {3, 3}, {2, 2}, {0, 0, 0, 0}, 1);
  ASSERT_TRUE(t.run().ok());
  EXPECT_EQ(t.out_info().shape, (Shape{1, 1, 2, 2}));
  testing::expect_near_all(t.out(), {13, 15, 23, 25});
  OpTest f = pool(OpType::kMaxPool, {1, 1, 5, 5}, iota(25), {3, 3}, {2, 2}, {0, 0, 0, 0}, 0);
  ASSERT_TRUE(f.run().ok());
  EXPECT_EQ(f.out_info().shape, (Shape{1, 1, 2, 2}));
  OpTest g = pool(OpType::kMaxPool, {1, 1, 6, 6}, iota(36), {3, 3}, {2, 2}, {0, 0, 0, 0}, 1);
  ASSERT_TRUE(g.run().ok());
  EXPECT_EQ(g.out_info().shape, (Shape{1, 1, 3, 3}));
  testing::expect_near_all(g.out(), {15, 17, 18, 27, 29, 30, 33, 35, 36});
}

struct PoolCase {
  int64_t n, c, h, w, kh, kw, sh, sw, dh, dw, pt, pl, pb, pr;
  bool ceil, include_pad;
};

int64_t out_size(int64_t in, int64_t k, int64_t s, int64_t d, int64_t p0, int64_t p1, bool ceil) {
  const double span = static_cast<double>(in + p0 + p1 - ((k - 1) * d + 1)) / static_cast<double>(s);
  int64_t o = static_cast<int64_t>(ceil ? std::ceil(span) : std::floor(span)) + 1;
  if (ceil && (o - 1) * s >= in + p0) --o;
  return o;
}

// Pads the input explicitly (with -inf or 0) and pools the padded image.
std::vector<double> naive_pool(const PoolCase& k, const std::vector<float>& x, bool is_max, int64_t oh_n,
                               int64_t ow_n) {
  std::vector<double> y;
  for (int64_t pl = 0; pl < k.n * k.c; ++pl)
    for (int64_t oh = 0; oh < oh_n; ++oh)
      for (int64_t ow = 0; ow < ow_n; ++ow) {
        double acc = is_max ? -INFINITY : 0.0;
        int64_t inside = 0, padded = 0;
        for (int64_t i = 0; i < k.kh; ++i)
          for (int64_t j = 0; j < k.kw; ++j) {
            const int64_t ih = oh * k.sh - k.pt + i * k.dh, iw = ow * k.sw - k.pl + j * k.dw;
            const bool in_pad_region = ih >= -k.pt && ih < k.h + k.pb && iw >= -k.pl && iw < k.w + k.pr;
            padded += in_pad_region;
            if (ih < 0 || ih >= k.h || iw < 0 || iw >= k.w) continue;
            const double v = x[static_cast<size_t>((pl * k.h + ih) * k.w + iw)];
            acc = is_max ? std::max(acc, v) : acc + v;
            ++inside;
          }
        if (!is_max) acc /= static_cast<double>(k.include_pad ? padded : inside);
        y.push_back(acc);
      }
  return y;
}

TEST(ComputePool, RandomAgainstNaive) {
  std::mt19937 rng(3);
  auto r = [&](int lo, int hi) { return static_cast<int64_t>(std::uniform_int_distribution<int>(lo, hi)(rng)); };
  for (int it = 0; it < 60; ++it) {
    PoolCase k{};
    k.n = r(1, 2);
    k.c = r(1, 3);
    k.kh = r(1, 4);
    k.kw = r(1, 4);
    k.sh = r(1, 3);
    k.sw = r(1, 3);
    const bool is_max = it % 2 == 0;
    k.dh = is_max ? r(1, 2) : 1;
    k.dw = is_max ? r(1, 2) : 1;
    k.pt = r(0, k.kh - 1);
    k.pl = r(0, k.kw - 1);
    k.pb = r(0, k.kh - 1);
    k.pr = r(0, k.kw - 1);
    k.h = r((k.kh - 1) * k.dh + 1, 12);
    k.w = r((k.kw - 1) * k.dw + 1, 12);
    k.ceil = r(0, 1) == 1;
    k.include_pad = r(0, 1) == 1;
    SCOPED_TRACE(::testing::Message() << "iteration " << it);
    const auto x = testing::random_floats(static_cast<size_t>(k.n * k.c * k.h * k.w), 50u + static_cast<uint32_t>(it));
    std::vector<float> y1;
    for (int threads : {1, 3}) {
      OpTest t = pool(is_max ? OpType::kMaxPool : OpType::kAveragePool, {k.n, k.c, k.h, k.w}, x, {k.kh, k.kw},
                      {k.sh, k.sw}, {k.pt, k.pl, k.pb, k.pr}, k.ceil);
      if (is_max) t.node().set_attr_ints("dilations", {k.dh, k.dw});
      if (!is_max) t.node().set_attr_int("count_include_pad", k.include_pad);
      ASSERT_TRUE(t.run(threads).ok()) << t.infer().to_string();
      const int64_t oh = out_size(k.h, k.kh, k.sh, k.dh, k.pt, k.pb, k.ceil);
      const int64_t ow = out_size(k.w, k.kw, k.sw, k.dw, k.pl, k.pr, k.ceil);
      ASSERT_EQ(t.out_info().shape, (Shape{k.n, k.c, oh, ow}));
      if (threads == 1) {
        testing::expect_near_all(t.out(), naive_pool(k, x, is_max, oh, ow));
        y1 = t.out();
      } else {
        testing::expect_bit_identical(y1, t.out());
      }
    }
  }
}

TEST(ComputePool, AutoPadSameUpper) {
  // 5 wide, k=2, s=2: out 3, total pad 1 at the end (SAME_UPPER) or the start (SAME_LOWER).
  const std::vector<float> x = {1, 2, 3, 4, 5};
  OpTest u(OpType::kMaxPool);
  u.input({1, 1, 1, 5}, x);
  u.node().set_attr_ints("kernel_shape", {1, 2});
  u.node().set_attr_ints("strides", {1, 2});
  u.node().set_attr_string("auto_pad", "SAME_UPPER");
  ASSERT_TRUE(u.run().ok());
  testing::expect_near_all(u.out(), {2, 4, 5});
  OpTest l(OpType::kAveragePool);
  l.input({1, 1, 1, 5}, x);
  l.node().set_attr_ints("kernel_shape", {1, 2});
  l.node().set_attr_ints("strides", {1, 2});
  l.node().set_attr_string("auto_pad", "SAME_LOWER");
  ASSERT_TRUE(l.run().ok());
  testing::expect_near_all(l.out(), {1, 2.5, 4.5});
}

TEST(ComputePool, GlobalAveragePool) {
  const auto x = testing::random_floats(2 * 3 * 4 * 5, 9);
  OpTest t(OpType::kGlobalAveragePool);
  t.input({2, 3, 4, 5}, x);
  ASSERT_TRUE(t.run(3).ok());
  EXPECT_EQ(t.out_info().shape, (Shape{2, 3, 1, 1}));
  std::vector<double> want;
  for (int p = 0; p < 6; ++p) {
    double s = 0;
    for (int i = 0; i < 20; ++i) s += x[static_cast<size_t>(p * 20 + i)];
    want.push_back(s / 20);
  }
  testing::expect_near_all(t.out(), want);
  OpTest r3(OpType::kGlobalAveragePool);
  r3.input({1, 2, 3}, {1, 2, 3, 4, 5, 6});
  ASSERT_TRUE(r3.run().ok());
  EXPECT_EQ(r3.out_info().shape, (Shape{1, 2, 1}));
  testing::expect_near_all(r3.out(), {2, 5});
}

TEST(ComputePool, Errors) {
  auto base = [](OpType op) {
    OpTest t(op, "pool_bad");
    t.input_meta(DType::kFloat32, {1, 2, 5, 5});
    t.node().set_attr_ints("kernel_shape", {3, 3});
    return t;
  };
  {
    OpTest t(OpType::kMaxPool, "pool_bad");
    t.input_meta(DType::kFloat32, {1, 2, 5, 5});
    testing::expect_error(t.infer(), {"pool_bad", "kernel_shape"});
  }
  {
    OpTest t = base(OpType::kMaxPool);
    t.node().set_attr_ints("kernel_shape", {7, 3});
    testing::expect_error(t.infer(), {"pool_bad", "larger than the padded input"});
  }
  {
    OpTest t = base(OpType::kAveragePool);
    t.node().set_attr_ints("strides", {0, 1});
    testing::expect_error(t.infer(), {"pool_bad", "strides", "0"});
  }
  {
    OpTest t = base(OpType::kMaxPool);
    t.outputs(2);
    Status s = t.infer();
    testing::expect_error(s, {"pool_bad", "Indices"});
    EXPECT_EQ(s.code(), StatusCode::kUnsupported);
  }
  {
    OpTest t = base(OpType::kMaxPool);
    t.node().set_attr_int("storage_order", 1);
    testing::expect_error(t.infer(), {"pool_bad", "storage_order"});
  }
  {
    OpTest t = base(OpType::kMaxPool);
    t.node().set_attr_int("count_include_pad", 1);  // AveragePool's, not MaxPool's
    testing::expect_error(t.infer(), {"pool_bad", "count_include_pad"});
  }
  {
    OpTest t = base(OpType::kAveragePool);
    t.node().set_attr_ints("pads", {3, 0, 0, 0});
    testing::expect_error(t.infer(), {"pool_bad", "pads"});
  }
  {
    OpTest t = base(OpType::kAveragePool);
    t.node().set_attr_int("ceil_mode", 2);
    testing::expect_error(t.infer(), {"pool_bad", "ceil_mode", "2"});
  }
  {
    OpTest t(OpType::kGlobalAveragePool, "gap");
    t.input_meta(DType::kFloat32, {4, 5});
    testing::expect_error(t.infer(), {"gap", "rank"});
  }
}

}  // namespace
}  // namespace synet
