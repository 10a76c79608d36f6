// The window form of the implicit-GEMM B panel (ref/qwindow_ref.h):
// - its definition equals the established row gatherer (qim2col_pack_rows)
//   on every pixel of the image, so the window form is the same convolution;
// - every SIMD window packer equals qwindow_pack_ref byte for byte over
//   random geometries (kernel 1/3/5, dilation 1-4, asymmetric pads, planes
//   narrower and shorter than a panel, partial last panels, K blocks that
//   start and end inside a tap), both XOR values, every panel width the
//   packer supports, with guard bytes after the panel.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "common/qconv_im2col.h"
#include "common/qgemm.h"
#include "platform/cpu_features.h"
#include "ref/qwindow_ref.h"

namespace synet {
namespace {

struct Geometry {
  ConvParams p;
  std::vector<uint8_t> x;
  QgemmWindowB b;
};

Geometry random_geometry(std::mt19937& rng) {
  std::uniform_int_distribution<int> u(0, 1 << 20);
  Geometry g;
  ConvParams& p = g.p;
  const int64_t k = 1 + 2 * (u(rng) % 3), dil = 1 + u(rng) % 4, span = dil * (k - 1);
  p.in_c = 4 * (1 + u(rng) % 12);
  p.in_h = p.out_h = 1 + u(rng) % 17;
  p.in_w = p.out_w = 1 + u(rng) % 23;
  p.kernel_h = p.kernel_w = k;
  p.dilation_h = p.dilation_w = dil;
  p.pad_top = u(rng) % (span + 1);  // the bottom / right pads make up the rest of the span
  p.pad_left = u(rng) % (span + 1);
  p.out_c = 1;
  g.x.resize(static_cast<size_t>(p.in_c * p.in_h * p.in_w));
  for (auto& v : g.x) v = static_cast<uint8_t>(u(rng));
  g.b = qwindow_of(p, g.x.data(), static_cast<uint8_t>(u(rng)));
  return g;
}

TEST(QwindowPack, DefinitionEqualsTheRowGatherer) {
  std::mt19937 rng(11);
  for (int iter = 0; iter < 200; ++iter) {
    Geometry g = random_geometry(rng);
    ASSERT_TRUE(qwindow_eligible(g.p));
    const int nr = 16;
    const int64_t n_total = g.p.in_h * g.p.in_w, k_total = g.p.in_c * g.b.taps;
    QIm2colSource src{&g.p, g.x.data(), g.b.pad};
    std::vector<uint8_t> rows(static_cast<size_t>(k_total * nr)), panel(static_cast<size_t>(k_total * nr));
    for (int64_t col0 = 0; col0 < n_total; col0 += nr) {
      qim2col_pack_rows(&src, col0, 0, k_total, nr, rows.data());
      qwindow_pack_ref(g.b, col0, 0, k_total, nr, 0, panel.data());
      for (int64_t k = 0; k < k_total; ++k)
        for (int j = 0; j < nr && col0 + j < n_total; ++j)
          ASSERT_EQ(panel[static_cast<size_t>(((k / 4) * nr + j) * 4 + k % 4)], rows[static_cast<size_t>(k * nr + j)])
              << "iter " << iter << " k " << k << " pixel " << col0 + j;
    }
  }
}

TEST(QwindowPack, SimdPackersEqualTheReference) {
  struct Packer {
    const char* name;
    QgemmWindowPackFn fn;
  };
  std::vector<Packer> packers;
#if defined(SYNET_HAVE_X86_KERNELS)
  if (isa_supported(IsaLevel::kAvx512, cpu_features())) packers.push_back({"avx512", qgemm_window_pack_avx512()});
#endif
  if (packers.empty()) GTEST_SKIP() << "no SIMD window packer runs on this CPU";
  std::mt19937 rng(12);
  std::uniform_int_distribution<int> u(0, 1 << 20);
  constexpr size_t kGuard = 256;
  for (const Packer& pk : packers)
    for (int iter = 0; iter < 300; ++iter) {
      Geometry g = random_geometry(rng);
      const int nr = 16 * (1 + iter % 4);
      const uint8_t x = iter % 3 == 0 ? 0x80 : 0;
      const int64_t n_total = g.p.in_h * g.p.in_w, k_total = g.p.in_c * g.b.taps;
      // A K block of whole 4-groups that may start and end inside a tap.
      const int64_t k0 = 4 * (u(rng) % (k_total / 4));
      const int64_t kc = 4 * (1 + u(rng) % ((k_total - k0) / 4));
      std::vector<uint8_t> want(static_cast<size_t>(kc * nr) + kGuard, 0xA5), got = want;
      for (int64_t col0 = 0; col0 < n_total; col0 += nr) {
        qwindow_pack_ref(g.b, col0, k0, kc, nr, x, want.data());
        pk.fn(g.b, col0, k0, kc, nr, x, got.data());
        ASSERT_EQ(std::memcmp(want.data(), got.data(), want.size()), 0)
            << pk.name << " iter " << iter << " nr " << nr << " col0 " << col0 << " k0 " << k0 << " kc " << kc
            << " " << g.p.in_c << "x" << g.p.in_h << "x" << g.p.in_w << " k" << g.p.kernel_h << " d"
            << g.p.dilation_h << " pads " << g.p.pad_top << "," << g.p.pad_left;
      }
    }
}

TEST(QwindowPack, EligibilityNeedsStrideOneSameSizeAndWholeChannelGroups) {
  ConvParams p;
  p.in_c = 8;
  p.out_c = 4;
  p.kernel_h = p.kernel_w = 3;
  p.in_h = p.out_h = 6;
  p.in_w = p.out_w = 7;
  p.pad_top = p.pad_left = 1;
  EXPECT_TRUE(qwindow_eligible(p));
  ConvParams q = p;
  q.stride_w = 2;
  EXPECT_FALSE(qwindow_eligible(q));
  q = p;
  q.out_w = 5;
  EXPECT_FALSE(qwindow_eligible(q));
  q = p;
  q.out_h = 4;
  EXPECT_FALSE(qwindow_eligible(q));
  q = p;
  q.in_c = 6;  // 6 channels: a 4-k group would straddle two taps
  EXPECT_FALSE(qwindow_eligible(q));
  q = p;
  q.group = 2;  // 4 channels per group
  EXPECT_TRUE(qwindow_eligible(q));
}

}  // namespace
}  // namespace synet
