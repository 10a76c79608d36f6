// MaxPool, AveragePool and GlobalAveragePool: each optimized kernel set
// against the reference. MaxPool and AveragePool must be exact (the vector
// path visits the taps in the reference's order and divides by the same
// count), over random geometries: kernels 1-5, strides 1-3 (1 and 2 have
// dedicated loads), dilation, asymmetric pads, ceil_mode, count_include_pad,
// and widths that leave every vector tail; NaN propagates through MaxPool.
// GlobalAveragePool and wide-window AveragePool (PSP bins) sum in another
// order: |error| <= 2e-6 of the values' magnitude.
// Three threads must give the same bits as one.
#include <gtest/gtest.h>

#include <random>

#include "vecops_test_util.h"

namespace synet::test {
namespace {

class PoolVec : public VecIsaTest {};

struct Geo {
  int64_t c, h, w, kh, kw, sh, sw, dh, dw, pt, pl, pb, pr;
  int64_t ceil_mode, cip;
};

std::vector<float> run_pool(OpType op, const Geo& g, const std::vector<float>& x, IsaLevel isa, int threads,
                            std::string* name = nullptr) {
  VecOpRun r(op);
  r.input(Shape{1, g.c, g.h, g.w}, x);
  r.node().set_attr_ints("kernel_shape", {g.kh, g.kw});
  r.node().set_attr_ints("strides", {g.sh, g.sw});
  r.node().set_attr_ints("pads", {g.pt, g.pl, g.pb, g.pr});
  r.node().set_attr_int("ceil_mode", g.ceil_mode);
  if (g.dh != 1 || g.dw != 1) r.node().set_attr_ints("dilations", {g.dh, g.dw});
  if (op == OpType::kAveragePool) r.node().set_attr_int("count_include_pad", g.cip);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

std::string describe(const Geo& g) {
  return "c" + std::to_string(g.c) + " " + std::to_string(g.h) + "x" + std::to_string(g.w) + " k" +
         std::to_string(g.kh) + "x" + std::to_string(g.kw) + " s" + std::to_string(g.sh) + "," + std::to_string(g.sw) +
         " d" + std::to_string(g.dh) + "," + std::to_string(g.dw) + " p" + std::to_string(g.pt) + std::to_string(g.pl) +
         std::to_string(g.pb) + std::to_string(g.pr) + " ceil" + std::to_string(g.ceil_mode) + " cip" +
         std::to_string(g.cip);
}

void check(OpType op, const Geo& g, IsaLevel isa, std::mt19937& rng) {
  auto x = randv(static_cast<size_t>(g.c * g.h * g.w), rng, -2.f, 2.f);
  if (op == OpType::kMaxPool && x.size() > 40) x[37] = NAN;
  std::string name;
  const auto want = run_pool(op, g, x, IsaLevel::kScalar, 1);
  const auto got = run_pool(op, g, x, isa, 1, &name);
  const std::string what = std::string(op_type_name(op)) + " " + describe(g);
  EXPECT_EQ(name, std::string(op == OpType::kMaxPool ? "maxpool" : "avgpool") + "_f32__" + isa_name(isa)) << what;
  expect_equal(got, want, what);
  expect_bitwise(run_pool(op, g, x, isa, 3), got, what + " 3 threads");
}

TEST_P(PoolVec, ModelGeometries) {
  std::mt19937 rng(61);
  for (OpType op : {OpType::kMaxPool, OpType::kAveragePool}) {
    check(op, {64, 120, 160, 3, 3, 2, 2, 1, 1, 1, 1, 1, 1, 0, 0}, GetParam(), rng);  // ResNet stem
    check(op, {8, 30, 40, 5, 5, 5, 5, 1, 1, 0, 0, 0, 0, 0, 0}, GetParam(), rng);     // PSP bins
    check(op, {8, 30, 40, 7, 7, 7, 7, 1, 1, 0, 0, 0, 0, 0, 0}, GetParam(), rng);      // just below the wide path
    check(op, {4, 33, 47, 3, 3, 1, 1, 1, 1, 1, 1, 1, 1, 0, 1}, GetParam(), rng);
  }
}

TEST_P(PoolVec, RandomGeometries) {
  std::mt19937 rng(62);
  std::uniform_int_distribution<int64_t> k(1, 5), s(1, 3), d(1, 2), wsz(1, 70), hsz(1, 12), bit(0, 1);
  int done = 0;
  for (int trial = 0; trial < 400 && done < 160; ++trial) {
    Geo g{};
    g.c = 3;
    g.kh = k(rng);
    g.kw = k(rng);
    g.sh = s(rng);
    g.sw = s(rng);
    g.dh = bit(rng) ? d(rng) : 1;
    g.dw = bit(rng) ? d(rng) : 1;
    g.h = hsz(rng) + (g.kh - 1) * g.dh;
    g.w = wsz(rng) + (g.kw - 1) * g.dw;
    // Pads stay below the kernel extent, as infer() requires.
    std::uniform_int_distribution<int64_t> ph(0, g.kh - 1), pw(0, g.kw - 1);
    g.pt = ph(rng);
    g.pb = ph(rng);
    g.pl = pw(rng);
    g.pr = pw(rng);
    g.ceil_mode = bit(rng);
    g.cip = bit(rng);
    for (OpType op : {OpType::kMaxPool, OpType::kAveragePool}) {
      if (op == OpType::kMaxPool && (g.dh != 1 || g.dw != 1) && bit(rng)) continue;
      check(op, g, GetParam(), rng);
      ++done;
    }
  }
  EXPECT_GE(done, 160);
}

// The PSP head's adaptive bins: windows >= 8 wide with < 16 outputs per row
// are averaged along the window (reordered sum: |error| <= 2e-6 of the
// values' magnitude, ~2); MaxPool over the same windows stays exact.
TEST_P(PoolVec, WideWindowsPspBins) {
  std::mt19937 rng(64);
  const Geo bins[] = {
      {16, 30, 40, 30, 40, 30, 40, 1, 1, 0, 0, 0, 0, 0, 0},  // 1x1
      {16, 30, 40, 15, 20, 15, 20, 1, 1, 0, 0, 0, 0, 0, 0},  // 2x2
      {16, 30, 42, 10, 14, 10, 14, 1, 1, 0, 0, 0, 0, 0, 0},  // 3x3 (input padded to 30x42)
      {16, 30, 40, 10, 14, 10, 13, 1, 1, 0, 0, 0, 0, 0, 0},  // 3x3 as lort's export has it: overlapping windows
      {4, 30, 37, 5, 12, 5, 12, 2, 1, 1, 2, 2, 1, 0, 0},     // dilated rows, padding, a row tail of 5
      {2, 9, 2100, 3, 300, 3, 300, 1, 1, 0, 0, 0, 0, 0, 0},  // rows wider than the column-sum buffer
      {8, 30, 40, 10, 10, 10, 10, 1, 1, 0, 0, 0, 0, 0, 0},   // 3x4
      {3, 20, 131, 4, 8, 4, 8, 1, 1, 0, 0, 0, 0, 0, 0},      // 16 outputs per row: the output-lane path
      {5, 31, 45, 11, 16, 10, 15, 1, 1, 2, 3, 1, 2, 1, 1},   // padded, count_include_pad
      {5, 31, 45, 11, 17, 10, 15, 1, 1, 2, 3, 1, 2, 0, 0},
  };
  for (const Geo& g : bins) {
    auto x = randv(static_cast<size_t>(g.c * g.h * g.w), rng, -2.f, 2.f);
    std::string name;
    const std::string what = describe(g);
    const auto want = run_pool(OpType::kAveragePool, g, x, IsaLevel::kScalar, 1);
    const auto got = run_pool(OpType::kAveragePool, g, x, GetParam(), 1, &name);
    EXPECT_EQ(name, std::string("avgpool_f32__") + isa_name(GetParam()));
    expect_close(got, want, 0, 4e-6, what);
    expect_bitwise(run_pool(OpType::kAveragePool, g, x, GetParam(), 3), got, what + " 3 threads");
    expect_equal(run_pool(OpType::kMaxPool, g, x, GetParam(), 2), run_pool(OpType::kMaxPool, g, x, IsaLevel::kScalar, 1),
                 what + " max");
  }
}

std::vector<float> run_gap(const Shape& s, const std::vector<float>& x, IsaLevel isa, int threads,
                           std::string* name = nullptr) {
  VecOpRun r(OpType::kGlobalAveragePool);
  r.input(s, x);
  auto y = r.run(isa, threads);
  if (name) *name = r.kernel_name();
  return y;
}

TEST_P(PoolVec, GlobalAveragePool) {
  std::mt19937 rng(63);
  for (Shape s : {Shape{1, 3, 1, 1}, Shape{1, 5, 1, 17}, Shape{1, 16, 15, 20}, Shape{2, 960, 15, 20},
                  Shape{1, 7, 33, 65}, Shape{1, 4, 197}}) {
    auto x = randv(static_cast<size_t>(s.numel()), rng, -1.f, 3.f);
    std::string name;
    const auto want = run_gap(s, x, IsaLevel::kScalar, 1);
    const auto got = run_gap(s, x, GetParam(), 1, &name);
    EXPECT_EQ(name, std::string("global_avgpool_f32__") + isa_name(GetParam()));
    // Values in [-1, 3]: mean |x| is about 1.25; the sums differ only in order.
    expect_close(got, want, 0, 2e-6 * 1.25, s.to_string());
    expect_bitwise(run_gap(s, x, GetParam(), 3), got, s.to_string() + " 3 threads");
  }
}

GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(PoolVec);
INSTANTIATE_TEST_SUITE_P(Isa, PoolVec, ::testing::ValuesIn(vec_isas()), isa_param_name);

}  // namespace
}  // namespace synet::test
