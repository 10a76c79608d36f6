// VecOps::transpose_act (the pixel-major convolution's output pass): every
// table (the portable 1-lane build included) against the scalar definition,
// bit for bit: row and channel counts with every vector tail, channel ranges
// that start mid-matrix, with and without a residual, every activation.
// Output rows carry guard floats past `rows`, and channels outside [c0, c1)
// must stay untouched.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "common/vecops.h"
#include "ref/sgemm_ref.h"
#include "str_cat.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

class TransposeActTest : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(TransposeActTest, MatchesTheScalarDefinition) {
  const VecOps& k = table(GetParam());
  std::mt19937 rng(41);
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  const ConvActivation acts[] = {ConvActivation::kNone, ConvActivation::kRelu, ConvActivation::kClip,
                                 ConvActivation::kHardSwish};
  constexpr float kSentinel = -777.f;
  int case_no = 0;
  for (int64_t rows : {1, 3, 4, 8, 15, 16, 17, 33, 49, 196})
    for (int64_t chans : {1, 5, 16, 21, 48, 67}) {
      const ConvActivation act = acts[case_no % 4];
      const bool with_res = case_no % 3 != 0;
      const int64_t ld_src = chans + case_no % 5;  // src rows may be padded
      const int64_t ld_dst = rows + 3;              // 3 guard floats per output row
      const int64_t c0 = chans > 16 ? 5 : 0, c1 = chans > 20 ? chans - 2 : chans;
      ++case_no;
      std::vector<float> src(static_cast<size_t>(rows * ld_src)), res(static_cast<size_t>(chans * ld_dst));
      for (float& v : src) v = u(rng);
      for (float& v : res) v = u(rng);
      std::vector<float> want(static_cast<size_t>(chans * ld_dst), kSentinel), got = want;
      for (int64_t c = c0; c < c1; ++c)
        for (int64_t r = 0; r < rows; ++r) {
          float v = src[r * ld_src + c];
          if (with_res) v += res[c * ld_dst + r];
          want[c * ld_dst + r] = sgemm_activate(act, -0.5f, 1.5f, v);
        }
      k.transpose_act(src.data(), ld_src, rows, with_res ? res.data() : nullptr, got.data(), ld_dst, act, -0.5f, 1.5f,
                      c0, c1);
      ASSERT_EQ(0, std::memcmp(got.data(), want.data(), want.size() * sizeof(float)))
          << cat("rows ", rows, " chans ", chans, " [", c0, ", ", c1, ") act ", static_cast<int>(act),
                     with_res ? " +res" : "", " table ", k.isa);
    }
}

INSTANTIATE_TEST_SUITE_P(AllTables, TransposeActTest, ::testing::ValuesIn(table_params()), table_label);

}  // namespace
}  // namespace synet::test
