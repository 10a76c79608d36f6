// The implicit-GEMM packers (common/conv_im2col.h) against im2col written out
// the obvious way, and VecOps::copy_even against its definition:
//  - im2col_pack_panel: panels that start mid-row, span several output rows
//    (1-pixel-wide maps: one segment per pixel), run past the last pixel,
//    and K ranges that start mid-(c, kh, kw); strides 1-3, dilation,
//    asymmetric and oversized padding, kernels wider than the per-segment
//    table (17 columns);
//  - im2col_pack_a (the pixel-major form) on the same geometries;
//  - both with and without a kernel set's copy_even, bit for bit (packing
//    only moves floats).
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "common/conv_im2col.h"
#include "common/vecops.h"
#include "str_cat.h"
#include "vecops_test_util.h"

namespace synet::test {
namespace {

ConvParams geometry(int64_t c, int64_t h, int64_t w, int64_t kh, int64_t kw, int64_t stride, int64_t dil,
                    int64_t pt, int64_t pl, int64_t pb, int64_t pr) {
  ConvParams p;
  p.in_c = c;
  p.in_h = h;
  p.in_w = w;
  p.out_c = 1;
  p.kernel_h = kh;
  p.kernel_w = kw;
  p.stride_h = p.stride_w = stride;
  p.dilation_h = p.dilation_w = dil;
  p.pad_top = pt;
  p.pad_left = pl;  // bottom / right padding only shape out_h / out_w
  p.out_h = (h + pt + pb - dil * (kh - 1) - 1) / stride + 1;
  p.out_w = (w + pl + pr - dil * (kw - 1) - 1) / stride + 1;
  return p;
}

// B[k][n] of the convolution of one image: k = (c, kh, kw), n = output pixel.
float im2col_at(const ConvParams& p, const std::vector<float>& x, int64_t k, int64_t n) {
  const int64_t khw = p.kernel_h * p.kernel_w;
  if (n >= p.out_h * p.out_w) return 0.f;
  const int64_t c = k / khw, ky = (k % khw) / p.kernel_w, kx = k % p.kernel_w;
  const int64_t iy = n / p.out_w * p.stride_h - p.pad_top + ky * p.dilation_h;
  const int64_t ix = n % p.out_w * p.stride_w - p.pad_left + kx * p.dilation_w;
  if (iy < 0 || iy >= p.in_h || ix < 0 || ix >= p.in_w) return 0.f;
  return x[static_cast<size_t>((c * p.in_h + iy) * p.in_w + ix)];
}

std::vector<ConvParams> geometries() {
  return {
      geometry(3, 31, 29, 7, 7, 2, 1, 3, 3, 3, 3),     // a stem
      geometry(5, 17, 23, 3, 3, 2, 1, 1, 1, 1, 1),     // strided 3x3
      geometry(4, 14, 14, 1, 1, 2, 1, 0, 0, 0, 0),     // 1x1 stride 2 (downsample)
      geometry(2, 19, 16, 3, 3, 1, 2, 2, 0, 1, 3),     // dilated, asymmetric padding
      geometry(3, 11, 13, 3, 5, 3, 1, 4, 5, 0, 2),     // stride 3, padding wider than a tap
      geometry(2, 9, 1, 3, 1, 1, 1, 1, 0, 1, 0),       // one output column: a segment per pixel
      geometry(2, 6, 40, 1, 17, 1, 1, 0, 8, 0, 8),     // 17 columns: past the per-segment table
      geometry(1, 5, 70, 2, 2, 2, 1, 0, 0, 1, 1),      // rows longer than a panel
  };
}

// One input image of p, uniform in [-1, 1].
std::vector<float> random_image(const ConvParams& p, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  std::vector<float> x(static_cast<size_t>(p.in_c * p.in_h * p.in_w));
  for (float& v : x) v = u(rng);
  return x;
}

class Im2colPackTest : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(Im2colPackTest, PanelsMatchIm2col) {
  const VecOps& ops = table(GetParam());
  std::mt19937 rng(61);
  for (const ConvParams& p : geometries()) {
    const std::vector<float> x = random_image(p, rng);
    const int64_t k_total = p.in_c * p.kernel_h * p.kernel_w, n_total = p.out_h * p.out_w;
    for (int nr : {8, 16, 48})
      for (int64_t col0 = 0; col0 < n_total; col0 += nr)
        for (int64_t k0 : {int64_t{0}, k_total / 3}) {
          const int64_t kc = k_total - k0 - (k0 > 0 ? 1 : 0);
          if (kc <= 0) continue;
          std::vector<float> want(static_cast<size_t>(kc * nr));
          for (int64_t r = 0; r < kc; ++r)
            for (int j = 0; j < nr; ++j) want[static_cast<size_t>(r * nr + j)] = im2col_at(p, x, k0 + r, col0 + j);
          for (bool with_table : {false, true}) {
            Im2colSource s{&p, x.data(), with_table ? ops.copy_even : nullptr};
            std::vector<float> got(want.size(), -777.f);
            im2col_pack_panel(&s, col0, k0, kc, nr, got.data());
            ASSERT_EQ(0, std::memcmp(got.data(), want.data(), want.size() * sizeof(float)))
                << cat("in ", p.in_c, "x", p.in_h, "x", p.in_w, " k ", p.kernel_h, "x", p.kernel_w, " s", p.stride_w,
                       " d", p.dilation_w, " nr ", nr, " col0 ", col0, " k0 ", k0, with_table ? " copy_even " : " ",
                       ops.isa);
          }
        }
  }
}

TEST_P(Im2colPackTest, PixelMajorPanelsMatchIm2col) {
  const VecOps& ops = table(GetParam());
  std::mt19937 rng(62);
  for (const ConvParams& p : geometries()) {
    const std::vector<float> x = random_image(p, rng);
    const int64_t k_total = p.in_c * p.kernel_h * p.kernel_w, n_total = p.out_h * p.out_w;
    for (int mr : {6, 8, 12}) {
      const int64_t panels = (n_total + mr - 1) / mr;
      std::vector<float> want(static_cast<size_t>(panels * k_total * mr));
      for (int64_t q = 0; q < panels; ++q)
        for (int64_t k = 0; k < k_total; ++k)
          for (int i = 0; i < mr; ++i)
            want[static_cast<size_t>((q * k_total + k) * mr + i)] = im2col_at(p, x, k, q * mr + i);
      Im2colSource s{&p, x.data(), ops.copy_even};
      std::vector<float> got(want.size(), -777.f);
      // Two K ranges, as two threads would pack them.
      im2col_pack_a(s, mr, 0, k_total / 2, got.data());
      im2col_pack_a(s, mr, k_total / 2, k_total, got.data());
      ASSERT_EQ(0, std::memcmp(got.data(), want.data(), want.size() * sizeof(float)))
          << cat("in ", p.in_c, "x", p.in_h, "x", p.in_w, " k ", p.kernel_h, "x", p.kernel_w, " s", p.stride_w,
                 " mr ", mr, " ", ops.isa);
    }
  }
}

TEST_P(Im2colPackTest, CopyEvenTakesEveryOtherFloat) {
  const VecOps& ops = table(GetParam());
  std::vector<float> src(2 * 100 + 1);
  for (size_t i = 0; i < src.size(); ++i) src[i] = static_cast<float>(i) * 0.5f - 7.f;
  for (int64_t n : {0, 1, 2, 7, 15, 16, 17, 31, 32, 33, 48, 63, 100}) {
    // Exactly 2n - 1 readable floats: a read of src[2n - 1] would leave the
    // vector (and ASan would report it).
    std::vector<float> tight(src.begin(), src.begin() + (n > 0 ? 2 * n - 1 : 0));
    std::vector<float> got(static_cast<size_t>(n) + 1, -777.f);
    ops.copy_even(tight.data(), got.data(), n);
    for (int64_t t = 0; t < n; ++t) ASSERT_EQ(got[static_cast<size_t>(t)], src[static_cast<size_t>(2 * t)]) << n;
    EXPECT_EQ(got[static_cast<size_t>(n)], -777.f) << "wrote past n = " << n << " (" << ops.isa << ")";
  }
}

INSTANTIATE_TEST_SUITE_P(AllTables, Im2colPackTest, ::testing::ValuesIn(table_params()), table_label);

}  // namespace
}  // namespace synet::test
