// Pixel metrics and object-centric FPR against brute-force definitions:
// pairwise Mann-Whitney AUROC (ties count half), sklearn's step-wise AP and
// the F1 maximum over every distinct threshold, on scores placed at bin
// centres so binning itself is exact.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "traversability_metrics.h"

namespace synet::eval {
namespace {

struct Exact {
  double auroc, ap, max_f, fpr_at_f;
};

Exact brute_force(const std::vector<float>& s, const std::vector<uint8_t>& y) {
  double pairs = 0, wins = 0;
  for (size_t i = 0; i < s.size(); ++i)
    for (size_t j = 0; j < s.size(); ++j)
      if (y[i] == 1 && y[j] == 0) {
        pairs += 1;
        wins += s[i] > s[j] ? 1.0 : (s[i] == s[j] ? 0.5 : 0.0);
      }
  std::map<float, std::pair<double, double>, std::greater<float>> by_score;  // score -> (pos, neg)
  double P = 0, N = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if (y[i] == 1) {
      by_score[s[i]].first += 1;
      P += 1;
    } else if (y[i] == 0) {
      by_score[s[i]].second += 1;
      N += 1;
    }
  }
  double tp = 0, fp = 0, ap = 0, prev_r = 0, best = -1, fpr = 0;
  for (const auto& [score, c] : by_score) {
    tp += c.first;
    fp += c.second;
    const double p = tp / (tp + fp), r = tp / P;
    ap += (r - prev_r) * p;
    prev_r = r;
    const double f = p + r > 0 ? 2 * p * r / (p + r) : 0;
    if (f > best) {
      best = f;
      fpr = fp / N;
    }
  }
  return {wins / pairs, ap, best, fpr};
}

float bin_centre(const ScoreHistogram& h, int b) {
  return static_cast<float>((h.edge(b) + h.edge(b + 1)) / 2);
}

TEST(PixelMetrics, MatchBruteForceOnRandomData) {
  std::mt19937 rng(5);
  const ScoreHistogram h;
  for (int trial = 0; trial < 5; ++trial) {
    const size_t n = 1500 + 300 * static_cast<size_t>(trial);
    std::vector<float> s(n);
    std::vector<uint8_t> y(n);
    std::normal_distribution<double> d(0.0, 0.3);
    std::uniform_int_distribution<int> few_bins(4000, 4040);  // many ties in trial 0
    for (size_t i = 0; i < n; ++i) {
      y[i] = static_cast<uint8_t>(rng() % 10 == 0 ? kLabelIgnore : rng() % 2);
      const double shift = y[i] == 1 ? 0.25 : -0.1;
      const int b = trial == 0 ? few_bins(rng) : h.bin(static_cast<float>(std::clamp(d(rng) + shift, -0.999, 0.999)));
      s[i] = bin_centre(h, b);
    }
    PixelMetricAccumulator acc(h);
    acc.add(s.data(), y.data(), n / 2);  // in two parts: accumulation across images
    acc.add(s.data() + n / 2, y.data() + n / 2, n - n / 2);
    const PixelMetrics m = acc.compute();
    const Exact e = brute_force(s, y);
    EXPECT_NEAR(m.auroc, e.auroc, 1e-12) << trial;
    EXPECT_NEAR(m.ap, e.ap, 1e-12) << trial;
    EXPECT_NEAR(m.max_f, e.max_f, 1e-12) << trial;
    EXPECT_NEAR(m.fpr, e.fpr_at_f, 1e-12) << trial;
    EXPECT_NEAR(m.fnr, 1 - m.recall, 1e-15);
    EXPECT_EQ(m.positives + m.negatives + m.ignored, n);
  }
}

TEST(PixelMetrics, PerfectReversedAndDegenerate) {
  const std::vector<float> s = {0.9f, 0.8f, 0.7f, -0.5f, -0.6f, NAN};
  const std::vector<uint8_t> y = {1, 1, 1, 0, 0, 1};
  PixelMetricAccumulator a;
  a.add(s.data(), y.data(), s.size());
  PixelMetrics m = a.compute();
  EXPECT_DOUBLE_EQ(m.auroc, 1.0);
  EXPECT_DOUBLE_EQ(m.ap, 1.0);
  EXPECT_DOUBLE_EQ(m.max_f, 1.0);
  EXPECT_DOUBLE_EQ(m.fpr, 0.0);
  EXPECT_DOUBLE_EQ(m.precision, 1.0);
  EXPECT_LE(m.threshold, 0.7);
  EXPECT_GT(m.threshold, -0.5);
  EXPECT_EQ(m.ignored, 1u);
  const std::vector<uint8_t> flipped = {0, 0, 0, 1, 1, 1};
  PixelMetricAccumulator b;
  b.add(s.data(), flipped.data(), s.size());
  EXPECT_DOUBLE_EQ(b.compute().auroc, 0.0);
  const std::vector<uint8_t> one_class = {1, 1, 1, 1, 1, 1};
  PixelMetricAccumulator c;
  c.add(s.data(), one_class.data(), s.size());
  EXPECT_TRUE(std::isnan(c.compute().auroc));
}

TEST(ObjectFpr, FractionAboveThreshold) {
  const ScoreHistogram h;
  std::vector<float> s;
  std::vector<uint8_t> mask;
  for (int i = 0; i < 100; ++i) {
    s.push_back(bin_centre(h, h.bin(-0.99f + 0.0198f * static_cast<float>(i))));  // spread over [-0.99, 0.99]
    mask.push_back(1);
  }
  s.push_back(0.99f);
  mask.push_back(0);  // outside every object: not counted
  ObjectFprAccumulator acc(h);
  acc.add(s.data(), mask.data(), s.size());
  EXPECT_EQ(acc.pixels(), 100u);
  const auto curve = acc.curve({-1.0, 0.0, 0.5, 1.0});
  ASSERT_EQ(curve.size(), 4u);
  EXPECT_DOUBLE_EQ(curve[0].fpr, 1.0);
  for (size_t k = 1; k < curve.size(); ++k) {
    // Brute force at the snapped threshold.
    double above = 0;
    for (size_t i = 0; i < 100; ++i) above += s[i] >= curve[k].threshold;
    EXPECT_DOUBLE_EQ(curve[k].fpr, above / 100) << curve[k].threshold;
    EXPECT_LE(curve[k].fpr, curve[k - 1].fpr);
  }
  EXPECT_DOUBLE_EQ(curve[3].fpr, 0.0);
}

}  // namespace
}  // namespace synet::eval
