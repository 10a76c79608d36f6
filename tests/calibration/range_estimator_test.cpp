// The calibration methods on histograms whose answer is worked out by hand
// (in the comments), plus the uint8/int8 parameter rules and the metrics.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "quant_metrics.h"
#include "range_estimator.h"
#include "trt_cache.h"

namespace synet::calib {
namespace {

TEST(TensorHistogram, TwoPassesBinAbsoluteValuesAndCountNonFinite) {
  TensorHistogram h;
  const std::vector<float> x = {0.f, 1.f, -2.f, NAN, INFINITY};
  h.observe_range(x);
  EXPECT_EQ(h.min(), -2.f);
  EXPECT_EQ(h.max(), 1.f);
  EXPECT_EQ(h.nonfinite(), 2u);
  EXPECT_FALSE(h.one_sided());
  h.start_histogram();
  EXPECT_FLOAT_EQ(h.bin_width(), 2.f / 2048);
  h.observe(x);
  const std::vector<float> beyond = {5.f};  // outside pass 1: the last bin
  h.observe(beyond);
  EXPECT_EQ(h.bins()[0], 1u);     // 0
  EXPECT_EQ(h.bins()[1024], 1u);  // |1| / (2/2048)
  EXPECT_EQ(h.bins()[2047], 2u);  // |-2| (the edge) and 5
  uint64_t total = 0;
  for (uint64_t c : h.bins()) total += c;
  EXPECT_EQ(total, 4u);
}

TEST(RangeMethods, MinMaxIsTheObservedRange) {
  TensorHistogram h;
  const std::vector<float> x = {-1.f, 3.f, 0.5f};
  h.observe_range(x);
  const Range r = choose_range(h, RangeMethod::kMinMax);
  EXPECT_EQ(r.lo, -1.f);
  EXPECT_EQ(r.hi, 3.f);
}

TEST(RangeMethods, PercentileDropsARareOutlier) {
  // 10000 values of 1.0 and one of 100: width = 100/2048 = 0.048828125, 1.0
  // lands in bin 20 (1/0.0488 = 20.48). 99.99 % of 10001 values = 9999.9999,
  // so 10000 values are needed: all of bin 20 -> T = 21 * width = 1.025390625.
  TensorHistogram h;
  std::vector<float> x(10000, 1.f);
  x.push_back(100.f);
  h.observe_range(x);
  h.start_histogram();
  h.observe(x);
  EXPECT_TRUE(h.one_sided());
  Range r = choose_range(h, RangeMethod::kPercentile, 99.99);
  EXPECT_EQ(r.hi, 21 * 0.048828125f);
  EXPECT_EQ(r.lo, 1.f);  // one-sided: the observed minimum (uint8_params adds 0)
  r = choose_range(h, RangeMethod::kPercentile, 100.0);
  EXPECT_EQ(r.hi, 100.f);
}

TEST(RangeMethods, EntropyStopsWhereQuantizationLosesNothing) {
  // One-sided (256 levels), width 1, counts j + 1 in bins 0..255, nothing else.
  // At i = 256 every level is one bin: Q == P, KL = 0. Every larger i merges
  // neighbouring bins of different counts: KL > 0. So T = 256.
  std::vector<uint64_t> bins(2048, 0);
  for (int j = 0; j < 256; ++j) bins[j] = j + 1;
  const TensorHistogram h = TensorHistogram::from_bins(0.f, 2048.f, bins);
  ASSERT_FLOAT_EQ(h.bin_width(), 1.f);
  EXPECT_EQ(choose_range(h, RangeMethod::kEntropy).hi, 256.f);
}

TEST(RangeMethods, EntropyKeepsAHeavyOutlierPopulation) {
  // As above plus 1e6 values in the last bin (97 % of the mass). Any i < 2048
  // folds them into P's last bin while Q's last level lacks them: KL ~ 0.97 *
  // ln(0.97 / q) is large. At i = 2048 (8 bins per level) the outlier bin is a
  // level of its own (bins 2040..2047, one non-empty) and matches exactly; only
  // the 3 % below is smoothed. So T = 2048, the maximum.
  std::vector<uint64_t> bins(2048, 0);
  for (int j = 0; j < 256; ++j) bins[j] = j + 1;
  bins[2047] = 1000000;
  const TensorHistogram h = TensorHistogram::from_bins(0.f, 2048.f, bins);
  EXPECT_EQ(choose_range(h, RangeMethod::kEntropy).hi, 2048.f);
}

TEST(RangeMethods, EntropyOfTwoSidedDataUses128LevelsPerSign) {
  // Two-sided: 128 levels. Counts j + 1 in bins 0..127 only: KL = 0 at i = 128.
  std::vector<uint64_t> bins(2048, 0);
  for (int j = 0; j < 128; ++j) bins[j] = j + 1;
  const TensorHistogram h = TensorHistogram::from_bins(-2048.f, 1000.f, bins);
  const Range r = choose_range(h, RangeMethod::kEntropy);
  EXPECT_EQ(r.hi, 128.f);
  EXPECT_EQ(r.lo, -128.f);
}

TEST(RangeMethods, MseBalancesClippingAgainstStepSize) {
  // Width 1, one-sided, 1e9 values in bin 0 and one in bin 2047 (centre 2047.5).
  // Cost of T = i: 1e9 * (i/255)^2 / 12 + (2047.5 - i)^2 = 1281.56 i^2 + (2047.5 - i)^2
  // (i < 2048). i = 1: 4 189 443.8; i = 2: 4 189 196.5; i = 3: 4 191 514.3; it
  // only grows from there, and i = 2048 costs (1e9 + 1) * 64.50 / 12 = 5.4e9.
  // So T = 2.
  std::vector<uint64_t> bins(2048, 0);
  bins[0] = 1000000000;
  bins[2047] = 1;
  const TensorHistogram h = TensorHistogram::from_bins(0.f, 2048.f, bins);
  EXPECT_EQ(choose_range(h, RangeMethod::kMse).hi, 2.f);
}

TEST(RangeMethods, MseOfOneBinClipsAtItsLowerEdge) {
  // 10 values in bin 1000 only (centre 1000.5). T = 1000 clips them: 10 * 0.5^2
  // = 2.5. T = 1001 keeps them: 10 * (1001/255)^2 / 12 = 12.8, and more above.
  // T = 999: 10 * 1.5^2 = 22.5, more below. So T = 1000.
  std::vector<uint64_t> bins(2048, 0);
  bins[1000] = 10;
  const TensorHistogram h = TensorHistogram::from_bins(0.f, 2048.f, bins);
  EXPECT_EQ(choose_range(h, RangeMethod::kMse).hi, 1000.f);
}

TEST(RangeMethods, NamesRoundTripAndUnknownIsAnError) {
  for (RangeMethod m : {RangeMethod::kMinMax, RangeMethod::kPercentile, RangeMethod::kEntropy, RangeMethod::kMse}) {
    auto back = parse_range_method(range_method_name(m));
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(*back, m);
  }
  EXPECT_FALSE(parse_range_method("kl").ok());
}

TEST(QuantParams, Uint8RangesContainZeroExactly) {
  QuantParams q = uint8_params({0.f, 2.55f});
  EXPECT_FLOAT_EQ(q.scale, 0.01f);
  EXPECT_EQ(q.zero_point, 0);
  q = uint8_params({-1.f, 1.55f});  // 2.55 wide: step 0.01, zero at 100 steps
  EXPECT_FLOAT_EQ(q.scale, 0.01f);
  EXPECT_EQ(q.zero_point, 100);
  q = uint8_params({0.5f, 2.f});  // widened to [0, 2]
  EXPECT_FLOAT_EQ(q.scale, 2.f / 255);
  EXPECT_EQ(q.zero_point, 0);
  q = uint8_params({-3.f, -1.f});  // widened to [-3, 0]
  EXPECT_FLOAT_EQ(q.scale, 3.f / 255);
  EXPECT_EQ(q.zero_point, 255);
  q = uint8_params({0.f, 0.f});
  EXPECT_EQ(q.scale, 1.f);
  EXPECT_EQ(q.zero_point, 0);
}

TEST(QuantParams, Int8WeightScalesPerChannelAndZeroChannelsStayFinite) {
  const std::vector<float> w = {1.f, -2.f, 0.f, 0.f, 0.5f, 0.25f};
  const std::vector<float> s = int8_weight_scales(w, 3);
  ASSERT_EQ(s.size(), 3u);
  EXPECT_FLOAT_EQ(s[0], 2.f / 127);
  EXPECT_EQ(s[1], 1.f);
  EXPECT_FLOAT_EQ(s[2], 0.5f / 127);
}

TEST(QuantMetrics, SqnrCosinePearson) {
  const std::vector<float> ref = {1.f, 1.f}, half = {1.f, 0.f};
  EXPECT_NEAR(sqnr_db(ref, half), 10 * std::log10(2.0), 1e-12);
  EXPECT_TRUE(std::isinf(sqnr_db(ref, ref)));
  const std::vector<float> a = {1.f, 2.f, 3.f}, b = {2.f, 4.f, 6.f}, c = {3.f, 2.f, 1.f};
  EXPECT_NEAR(pearson_correlation(a, b), 1.0, 1e-12);
  EXPECT_NEAR(pearson_correlation(a, c), -1.0, 1e-12);
  // A positive offset: cosine stays high, Pearson shows the maps disagree.
  const std::vector<float> m1 = {10.f, 11.f, 10.f, 11.f}, m2 = {11.f, 10.f, 11.f, 10.f};
  EXPECT_GT(cosine_similarity(m1, m2), 0.99);
  EXPECT_NEAR(pearson_correlation(m1, m2), -1.0, 1e-12);
  const std::vector<float> x = {1.f, 0.f}, y = {0.f, 1.f};
  EXPECT_EQ(cosine_similarity(x, y), 0.0);
}

}  // namespace
}  // namespace synet::calib

namespace synet::calib {
namespace {

TEST(TrtCache, SymmetricScaleAsBigEndianHex) {
  // amax 127 -> scale 1.0 = 0x3f800000; amax 2.54 -> 0.02 = 0x3ca3d70a; an
  // all-zero tensor gets 1/127 = 0x3c010204.
  const std::string cache = trt_calibration_cache({{"input", {-127.f, 3.f}}, {"relu_out", {0.f, 2.54f}}, {"zeros", {0.f, 0.f}}});
  EXPECT_EQ(cache, "TRT-8601-EntropyCalibration2\ninput: 3f800000\nrelu_out: 3ca3d70a\nzeros: 3c010204\n");
}

}  // namespace
}  // namespace synet::calib
