// Winograd F(4x4) transforms (kernels/common/winograd_f43_impl.h) on every
// kernel set this CPU runs, against B^T d B and A^T M A computed in double.
// Where a vector of tiles lies along rows of tiles the transforms load each
// patch row (AVX-512) and store each row of outputs as one stretch;
// elsewhere (dilated columns, rows too short for the vector) they gather and
// store tile by tile. The cases take both, with tile subsets that start and
// end mid-row, edge tiles cut by the map and by padding, and the epilogues.
// The input plane sits between NaN guards and every output pixel outside
// the given tiles and channels must keep its sentinel, so a load or a store
// a row, a tile or a plane off fails.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "common/winograd_f43.h"
#include "kernel_test_util.h"
#include "ref/sgemm_ref.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)

constexpr float kSentinel = 12345.f;

struct Case {
  int64_t out_h, out_w, dil_h, dil_w;
  int64_t first, count;  // the tiles given: [first, first + count) of the layer's list, count -1: to the end
  ConvActivation act;
  bool bias, residual;
};

std::string describe(const Case& k) {
  return std::to_string(k.out_h) + "x" + std::to_string(k.out_w) + " dil " + std::to_string(k.dil_h) + "," +
         std::to_string(k.dil_w) + " tiles from " + std::to_string(k.first) + " count " + std::to_string(k.count);
}

class WinogradF43TransformsTest : public ::testing::TestWithParam<IsaLevel> {};

TEST_P(WinogradF43TransformsTest, OutputMatchesDoubleReferenceAndWritesOnlyItsTiles) {
  const WinoTransforms& tr = winograd_f43_transforms(GetParam());
  static const double kA[4][6] = {
      {1, 1, 1, 1, 1, 0}, {0, 1, -1, 2, -2, 0}, {0, 1, 1, 4, 4, 0}, {0, 1, -1, 8, -8, 1}};
  const Case cases[] = {
      {56, 56, 1, 1, 0, -1, ConvActivation::kRelu, true, true},        // resnet50 layer1: 14 tiles a row
      {28, 28, 1, 1, 0, -1, ConvActivation::kNone, true, false},       // 7 a row
      {30, 37, 1, 1, 5, 23, ConvActivation::kClip, false, true},       // subset from mid-row, cut last column
      {13, 15, 1, 1, 0, -1, ConvActivation::kHardSwish, true, true},   // 4 a row: tile by tile on AVX-512
      {5, 3, 1, 1, 0, -1, ConvActivation::kRelu, true, false},         // one tile, cut both ways
      {1, 50, 1, 1, 2, -1, ConvActivation::kNone, false, false},       // one row of 13
      {22, 41, 2, 1, 3, 40, ConvActivation::kRelu, true, true},        // dilated rows: two phases
      {29, 34, 2, 2, 0, -1, ConvActivation::kClip, true, true},        // dilated columns: tile by tile
      {18, 23, 1, 1, 0, 1, ConvActivation::kNone, true, false},        // a single tile
  };
  std::mt19937 rng(43);
  for (const Case& k : cases) {
    ConvParams p;
    p.out_h = k.out_h;
    p.out_w = k.out_w;
    p.dilation_h = k.dil_h;
    p.dilation_w = k.dil_w;
    const int64_t total = winograd_f43_tiles(p, nullptr, 0);
    std::vector<WinoTile> all(static_cast<size_t>(total));
    winograd_f43_tiles(p, all.data(), total);
    const int64_t first = k.first, n = k.count < 0 ? total - first : k.count;
    ASSERT_GT(n, 0) << describe(k);
    const WinoTile* tiles = all.data() + first;

    const int64_t oc = 5, oc0 = 1, oc1 = 4;  // planes 0 and 4 must stay untouched
    const int64_t ldm = n + 3, xi_stride = oc * ldm;
    const std::vector<float> m = randv(static_cast<size_t>(kWinoPoints * xi_stride), rng);
    const std::vector<float> bias = randv(static_cast<size_t>(oc), rng);
    const int64_t plane = k.out_h * k.out_w;
    const std::vector<float> residual = randv(static_cast<size_t>(oc * plane), rng, -8.f, 8.f);
    WinoEpilogue ep;
    ep.bias = k.bias ? bias.data() : nullptr;
    ep.residual = k.residual ? residual.data() : nullptr;
    ep.act = k.act;
    ep.clip_min = -2.f;
    ep.clip_max = 3.f;
    // A guard plane past the last, for stores that run off the end.
    std::vector<float> y(static_cast<size_t>((oc + 1) * plane), kSentinel);
    const WinoGeometry g{k.out_h, k.out_w, k.out_h, k.out_w, k.dil_h, k.dil_w};
    tr.output(g, tiles, n, m.data(), ldm, xi_stride, oc0, oc1, ep, y.data());

    std::vector<float> want(y.size(), kSentinel);
    for (int64_t o = oc0; o < oc1; ++o)
      for (int64_t t = 0; t < n; ++t) {
        double mt[6][6];
        for (int a = 0; a < 6; ++a)
          for (int b = 0; b < 6; ++b) mt[a][b] = m[static_cast<size_t>((a * 6 + b) * xi_stride + o * ldm + t)];
        for (int r = 0; r < 4; ++r)
          for (int s = 0; s < 4; ++s) {
            const int64_t yy = tiles[t].oy + r * k.dil_h, xx = tiles[t].ox + s * k.dil_w;
            if (yy >= k.out_h || xx >= k.out_w) continue;
            double acc = 0;
            for (int a = 0; a < 6; ++a)
              for (int b = 0; b < 6; ++b) acc += kA[r][a] * mt[a][b] * kA[s][b];
            const size_t at = static_cast<size_t>(o * plane + yy * k.out_w + xx);
            if (k.bias) acc += bias[static_cast<size_t>(o)];
            if (k.residual) acc += residual[at];
            want[at] = sgemm_activate(k.act, ep.clip_min, ep.clip_max, static_cast<float>(acc));
          }
      }
    int bad = 0;
    for (size_t i = 0; i < y.size() && bad < 5; ++i) {
      const bool expect_untouched = want[i] == kSentinel;
      const bool ok = expect_untouched ? y[i] == kSentinel
                                       : std::fabs(y[i] - want[i]) <= 2e-5f * std::max(1.f, std::fabs(want[i]));
      if (!ok) {
        ++bad;
        ADD_FAILURE() << describe(k) << ": element " << i << " (plane " << static_cast<int64_t>(i) / plane
                      << ", row " << (static_cast<int64_t>(i) % plane) / k.out_w << ", col "
                      << static_cast<int64_t>(i) % k.out_w << ") is " << y[i] << ", want "
                      << (expect_untouched ? "untouched" : std::to_string(want[i]));
      }
    }
  }
}

struct InCase {
  int64_t in_h, in_w, dil_h, dil_w, pad_t, pad_l, pad_b, pad_r;
  int64_t block;  // tiles per block (a multiple of 48); the test runs every block
};

TEST_P(WinogradF43TransformsTest, InputMatchesDoubleReferenceInsideTheImageOnly) {
  const WinoTransforms& tr = winograd_f43_transforms(GetParam());
  static const double kBT[6][6] = {{4, 0, -5, 0, 1, 0},  {0, -4, -4, 1, 1, 0}, {0, 4, -4, -1, 1, 0},
                                   {0, -2, -1, 2, 1, 0}, {0, 2, -1, -2, 1, 0}, {0, 4, 0, -5, 0, 1}};
  const InCase cases[] = {
      {56, 56, 1, 1, 1, 1, 1, 1, 48},   // resnet50 layer1: vectors over two rows of 14 tiles
      {28, 28, 1, 1, 1, 1, 1, 1, 96},   // 7 tiles a row: three runs
      {33, 45, 1, 1, 0, 2, 3, 0, 48},   // asymmetric padding, cut edge tiles
      {15, 13, 1, 1, 1, 1, 1, 1, 48},   // 4 tiles a row: gathered on AVX-512
      {6, 70, 1, 1, 0, 0, 0, 0, 48},    // one row of tiles, no padding
      {40, 37, 2, 1, 2, 1, 2, 1, 48},   // dilated rows
      {34, 31, 2, 2, 2, 2, 2, 2, 48},   // dilated columns: gathered
  };
  std::mt19937 rng(44);
  for (const InCase& k : cases) {
    ConvParams p;
    p.in_h = k.in_h;
    p.in_w = k.in_w;
    p.dilation_h = k.dil_h;
    p.dilation_w = k.dil_w;
    p.pad_top = k.pad_t;
    p.pad_left = k.pad_l;
    p.out_h = k.in_h + k.pad_t + k.pad_b - 2 * k.dil_h;
    p.out_w = k.in_w + k.pad_l + k.pad_r - 2 * k.dil_w;
    const int64_t total = winograd_f43_tiles(p, nullptr, 0);
    std::vector<WinoTile> tiles(static_cast<size_t>(total));
    winograd_f43_tiles(p, tiles.data(), total);
    const WinoGeometry g{p.in_h, p.in_w, p.out_h, p.out_w, p.dilation_h, p.dilation_w};
    const int64_t ld = (total + k.block - 1) / k.block * k.block;
    std::vector<int32_t> idx(static_cast<size_t>(ld * kWinoPoints));
    std::vector<float> keep(idx.size());
    winograd_gather_table(g, tiles.data(), total, ld, kWinoAlpha, idx.data(), keep.data());

    const int64_t channels = 3, plane = k.in_h * k.in_w, guard = 64;
    std::vector<float> xbuf(static_cast<size_t>(channels * plane + 2 * guard), std::nanf(""));
    const std::vector<float> vals = randv(static_cast<size_t>(channels * plane), rng);
    std::copy(vals.begin(), vals.end(), xbuf.begin() + guard);
    const float* x = xbuf.data() + guard;
    const int nr = 48;
    const int64_t xi_stride = channels * k.block + 16;
    std::vector<float> v(static_cast<size_t>(kWinoPoints * xi_stride));
    for (int64_t t_first = 0; t_first < total; t_first += k.block) {
      const int64_t n_live = std::min(k.block, total - t_first);
      const int64_t n_pad = (n_live + nr - 1) / nr * nr;
      std::fill(v.begin(), v.end(), kSentinel);
      // Channels 1-2 only: channel 0's plane is read by nobody.
      tr.input(g, tiles.data(), idx.data(), keep.data(), t_first, n_live, n_pad, x, plane, 1, channels, channels, nr,
               v.data(), xi_stride);
      int bad = 0;
      for (int64_t c = 1; c < channels && bad < 5; ++c)
        for (int64_t t = 0; t < n_live && bad < 5; ++t) {
          const WinoTile& tile = tiles[static_cast<size_t>(t_first + t)];
          double d[6][6];
          for (int i = 0; i < 6; ++i)
            for (int j = 0; j < 6; ++j) {
              const int64_t yy = tile.iy + i * k.dil_h, xx = tile.ix + j * k.dil_w;
              d[i][j] = yy < 0 || yy >= k.in_h || xx < 0 || xx >= k.in_w ? 0.0 : x[c * plane + yy * k.in_w + xx];
            }
          for (int a = 0; a < 6 && bad < 5; ++a)
            for (int b = 0; b < 6 && bad < 5; ++b) {
              double acc = 0;
              for (int i = 0; i < 6; ++i)
                for (int j = 0; j < 6; ++j) acc += kBT[a][i] * d[i][j] * kBT[b][j];
              const float got = v[static_cast<size_t>((a * 6 + b) * xi_stride + (t / nr) * channels * nr + c * nr +
                                                      t % nr)];
              if (!(std::fabs(got - acc) <= 1e-4 * std::max(1.0, std::fabs(acc)))) {
                ++bad;
                ADD_FAILURE() << k.in_h << "x" << k.in_w << " dil " << k.dil_h << "," << k.dil_w << " block from "
                              << t_first << ": channel " << c << " tile " << t << " frequency " << a * 6 + b
                              << " is " << got << ", want " << acc;
              }
            }
        }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(AllIsas, WinogradF43TransformsTest, ::testing::ValuesIn(runnable_isas(true)),
                         [](const ::testing::TestParamInfo<IsaLevel>& i) { return std::string(isa_label(i.param)); });

}  // namespace
}  // namespace synet
