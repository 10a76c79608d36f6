// reduce_rows_f32 (kernels/common/reduce_rows.h) against the generic
// reference, bit for bit: every kind, random [outer, red, inner] extents
// around the 256-output chunk, NaN, infinities and 1 vs 3 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "common/reduce_rows.h"
#include "thread_pool.h"

namespace synet {
namespace {

TEST(ReduceRows, EqualsTheReferenceBitForBit) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-4.f, 4.f);
  const int64_t inners[] = {1, 16, 17, 255, 256, 257, 1200};
  ThreadPool pool3(3);
  for (ReduceKind kind : {ReduceKind::kSum, ReduceKind::kMean, ReduceKind::kL2, ReduceKind::kMax})
    for (int64_t inner : inners)
      for (int64_t outer : {1, 3})
        for (int64_t red : {1, 7, 128}) {
          std::vector<float> x(static_cast<size_t>(outer * red * inner));
          for (auto& v : x) v = u(rng);
          if (x.size() > 5) {
            x[1] = std::numeric_limits<float>::quiet_NaN();
            x[3] = std::numeric_limits<float>::infinity();
            x[4] = -std::numeric_limits<float>::infinity();
          }
          const int64_t dims3[3] = {outer, red, inner};
          const bool red3[3] = {false, true, false};
          const ReduceParams p = make_reduce_params(kind, 3, dims3, red3);
          int64_t o = 0, r = 0, i = 0;
          ASSERT_TRUE(reduce_rows_shape(p, &o, &r, &i));
          std::vector<float> want(static_cast<size_t>(outer * inner)), got(want.size(), 1.f), got3(want.size(), 2.f);
          reduce_f32_ref(p, x.data(), want.data(), nullptr);
          reduce_rows_f32(kind, o, r, i, x.data(), got.data(), nullptr);
          reduce_rows_f32(kind, o, r, i, x.data(), got3.data(), &pool3);
          ASSERT_EQ(std::memcmp(want.data(), got.data(), want.size() * sizeof(float)), 0)
              << "kind " << static_cast<int>(kind) << " " << outer << "x" << red << "x" << inner;
          ASSERT_EQ(std::memcmp(want.data(), got3.data(), want.size() * sizeof(float)), 0);
        }
}

TEST(ReduceRows, ShapeNeedsOneReducedBlockBeforeAKeptOne) {
  int64_t o = 0, r = 0, i = 0;
  const int64_t d2[2] = {5, 9};
  const bool first[2] = {true, false}, last[2] = {false, true};
  EXPECT_TRUE(reduce_rows_shape(make_reduce_params(ReduceKind::kSum, 2, d2, first), &o, &r, &i));
  EXPECT_EQ(o, 1);
  EXPECT_EQ(r, 5);
  EXPECT_EQ(i, 9);
  EXPECT_TRUE(reduce_rows_shape(make_reduce_params(ReduceKind::kSum, 2, d2, last), &o, &r, &i));
  EXPECT_EQ(o, 5);
  EXPECT_EQ(r, 9);
  EXPECT_EQ(i, 1);
  const bool none[2] = {false, false};
  EXPECT_TRUE(reduce_rows_shape(make_reduce_params(ReduceKind::kSum, 2, d2, none), &o, &r, &i));
  EXPECT_EQ(r, 1);
  EXPECT_EQ(i, 45);
  const int64_t d4[4] = {2, 3, 4, 5};
  const bool mid[4] = {false, true, true, false}, split[4] = {true, false, true, false};
  EXPECT_TRUE(reduce_rows_shape(make_reduce_params(ReduceKind::kL2, 4, d4, mid), &o, &r, &i));
  EXPECT_EQ(r, 12);
  EXPECT_FALSE(reduce_rows_shape(make_reduce_params(ReduceKind::kL2, 4, d4, split), &o, &r, &i));
}

}  // namespace
}  // namespace synet
