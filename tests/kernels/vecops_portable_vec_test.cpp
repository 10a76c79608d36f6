// The VecOps tables driven directly (kernels/common/vecops_run.h), including
// the portable 1-lane build that the op tests never select on x86: its
// scalar VecF variants of gather / load_even / vmax_nan must agree with the
// wide ones. Same tolerances as the per-op tests.
#include <gtest/gtest.h>

#include <random>

#include "common/vecops.h"
#include "common/vecops_run.h"
#include "ref/gelu_ref.h"
#include "ref/layernorm_ref.h"
#include "ref/pool_ref.h"
#include "ref/resize_ref.h"
#include "ref/softmax_ref.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

// kScalar stands for the portable table here (ops never pick it: they use the reference).
class VecOpsTable : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(VecOpsTable, DriversAgainstReference) {
  std::mt19937 rng(81);
  ThreadPool pool(2);
  const VecOps* k = GetParam() == IsaLevel::kScalar ? &vec_ops_portable() : vec_ops(GetParam());
  ASSERT_NE(k, nullptr);
  {  // softmax rows, with a tail
    const SoftmaxParams p{5, 37, 1};
    auto x = randv(185, rng, -9.f, 9.f);
    std::vector<float> want(185), got(185);
    softmax_f32_ref(p, x.data(), want.data(), nullptr);
    softmax_f32_vec(*k, p, x.data(), got.data(), &pool);
    expect_close(got, want, 2e-6, 1e-30, "softmax");
  }
  {  // layernorm
    LayerNormParams p;
    p.rows = 3;
    p.norm = 45;
    auto x = randv(135, rng, 4.f, 6.f), g = randv(45, rng), b = randv(45, rng);
    std::vector<float> want(135), got(135);
    layernorm_f32_ref(p, x.data(), g.data(), b.data(), want.data(), nullptr);
    layernorm_f32_vec(*k, p, x.data(), g.data(), b.data(), got.data(), &pool);
    expect_close(got, want, 4e-6, 4e-6, "layernorm");
  }
  {  // gelu
    auto x = randv(77, rng, -5.f, 5.f);
    std::vector<float> want(77), got(77);
    gelu_f32_ref(x.data(), want.data(), 77, nullptr);
    gelu_f32_vec(*k, x.data(), got.data(), 77, &pool);
    expect_close(got, want, 4e-7, 1e-6, "gelu");
  }
  {  // 3x3 s2 max / average pool (load_even, vmax_nan)
    PoolParams p;
    p.planes = 2;
    p.in_h = 9;
    p.in_w = 41;
    p.kernel_h = p.kernel_w = 3;
    p.stride_h = p.stride_w = 2;
    p.pad_top = p.pad_left = p.pad_bottom = p.pad_right = 1;
    p.out_h = 5;
    p.out_w = 21;
    auto x = randv(2 * 9 * 41, rng);
    x[100] = NAN;
    std::vector<float> want(2 * 5 * 21), got(want.size());
    maxpool2d_f32_ref(p, x.data(), want.data(), nullptr);
    maxpool2d_f32_vec(*k, p, x.data(), got.data(), &pool);
    expect_equal(got, want, "maxpool");
    avgpool2d_f32_ref(p, x.data(), want.data(), nullptr);
    avgpool2d_f32_vec(*k, p, x.data(), got.data(), &pool);
    expect_equal(got, want, "avgpool");
  }
  for (ResizeMode mode : {ResizeMode::kNearest, ResizeMode::kLinear}) {  // gather
    ResizeParams p;
    p.planes = 2;
    p.in_h = 5;
    p.in_w = 13;
    p.out_h = 11;
    p.out_w = 29;
    p.mode = mode;
    const ResizeAxisTable rows =
        make_resize_axis(mode, ResizeCoord::kHalfPixel, ResizeNearest::kRoundPreferFloor, 5, 11, 11.f / 5);
    const ResizeAxisTable cols =
        make_resize_axis(mode, ResizeCoord::kHalfPixel, ResizeNearest::kRoundPreferFloor, 13, 29, 29.f / 13);
    p.rows = &rows;
    p.cols = &cols;
    ResizeColumns vc;
    ASSERT_TRUE(make_resize_columns(cols, p.in_w, &vc));
    auto x = randv(2 * 5 * 13, rng);
    std::vector<float> want(2 * 11 * 29), got(want.size()), scratch(2 * resize_slot_floats(p) + 16);
    resize2d_f32_ref(p, x.data(), want.data(), nullptr);
    resize2d_f32_vec(*k, p, vc, x.data(), got.data(), scratch.data(), 2, &pool);
    expect_equal(got, want, mode == ResizeMode::kLinear ? "resize linear" : "resize nearest");
  }
}

INSTANTIATE_TEST_SUITE_P(Tables, VecOpsTable, ::testing::ValuesIn(table_params()), table_label);

}  // namespace
}  // namespace synet::test
