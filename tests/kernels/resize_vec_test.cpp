// Resize (nearest and linear, every coordinate mode the op takes): each
// optimized kernel set against the reference, exactly (the same float
// operations per element, no FMA), for up- and downsampling, integer and
// fractional scales, scales and sizes inputs, and widths that leave every
// vector tail; the PSP head's 30x40 -> 240x320 upsample included. Three
// threads (with their own scratch rows) must give the same bits as one.
#include <gtest/gtest.h>

#include <random>

#include "str_cat.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

class ResizeVec : public VecIsaTest {};

struct ResizeCase {
  Shape x;
  std::string mode, coord, nearest;
  std::vector<float> scales;     // or
  std::vector<int64_t> sizes;
};

std::vector<float> run_resize(const ResizeCase& c, const std::vector<float>& x, IsaLevel isa, int threads,
                              std::string* name = nullptr) {
  VecOpRun r(OpType::kResize);
  r.input(c.x, x).absent();
  if (!c.scales.empty()) {
    r.input(Shape{4}, c.scales, true);
  } else {
    r.input(Shape{0}, {}, true);
    r.input_i64(Shape{4}, c.sizes);
  }
  r.node().set_attr_string("mode", c.mode);
  r.node().set_attr_string("coordinate_transformation_mode", c.coord);
  r.node().set_attr_string("nearest_mode", c.nearest);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

void check(const ResizeCase& c, IsaLevel isa, std::mt19937& rng) {
  auto x = randv(static_cast<size_t>(c.x.numel()), rng, -4.f, 4.f);
  std::string name;
  const auto want = run_resize(c, x, IsaLevel::kScalar, 1);
  const auto got = run_resize(c, x, isa, 1, &name);
  std::string what = cat(c.mode, " ", c.coord, " ", c.nearest, " ", c.x.to_string(), " ->");
  for (float s : c.scales) what += cat(" ", s);
  for (int64_t s : c.sizes) what += cat(" ", s);
  EXPECT_EQ(name, std::string("resize_f32__") + isa_name(isa)) << what;
  expect_equal(got, want, what);
  expect_bitwise(run_resize(c, x, isa, 3), got, what + " 3 threads");
}

TEST_P(ResizeVec, EveryModeUpAndDown) {
  std::mt19937 rng(71);
  const char* coords[] = {"half_pixel", "pytorch_half_pixel", "align_corners", "asymmetric", "tf_half_pixel_for_nn"};
  const std::vector<float> scale_sets[] = {{1, 1, 2, 2}, {1, 1, 0.5f, 0.5f}, {1, 1, 1.7f, 2.3f}, {1, 1, 0.6f, 1.f},
                                           {1, 1, 8, 8}};
  for (const char* mode : {"nearest", "linear"}) {
    for (const char* coord : coords) {
      if (std::string(mode) == "linear" && std::string(coord) == "tf_half_pixel_for_nn") continue;
      for (const auto& s : scale_sets) {
        check({Shape{1, 3, 7, 19}, mode, coord, "round_prefer_floor", s, {}}, GetParam(), rng);
      }
      check({Shape{1, 2, 9, 33}, mode, coord, "floor", {}, {1, 2, 17, 65}}, GetParam(), rng);
      check({Shape{1, 2, 16, 16}, mode, coord, "ceil", {}, {1, 2, 5, 15}}, GetParam(), rng);
      check({Shape{2, 2, 5, 1}, mode, coord, "round_prefer_ceil", {}, {2, 2, 11, 17}}, GetParam(), rng);
    }
  }
}

TEST_P(ResizeVec, PspHeadUpsample) {
  std::mt19937 rng(72);
  check({Shape{1, 19, 30, 40}, "linear", "align_corners", "round_prefer_floor", {}, {1, 19, 240, 320}}, GetParam(),
        rng);
  check({Shape{1, 19, 30, 40}, "linear", "half_pixel", "round_prefer_floor", {1, 1, 8, 8}, {}}, GetParam(), rng);
  check({Shape{1, 8, 30, 40}, "nearest", "asymmetric", "floor", {1, 1, 2, 2}, {}}, GetParam(), rng);
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(ResizeVec);
INSTANTIATE_TEST_SUITE_P(Isa, ResizeVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
