#include "traversability_metrics.h"

#include <algorithm>
#include <cmath>

namespace synet::eval {

ScoreHistogram::ScoreHistogram(float lo, float hi) : lo_(lo), hi_(hi > lo ? hi : lo + 1.f) {
  scale_ = kBins / (static_cast<double>(hi_) - lo_);
}

int ScoreHistogram::bin(float s) const {
  const double b = std::floor((static_cast<double>(s) - lo_) * scale_);
  return static_cast<int>(std::clamp(b, 0.0, static_cast<double>(kBins - 1)));
}

double ScoreHistogram::edge(int b) const { return lo_ + b / scale_; }

PixelMetricAccumulator::PixelMetricAccumulator(ScoreHistogram h)
    : h_(h), pos_(ScoreHistogram::kBins, 0), neg_(ScoreHistogram::kBins, 0) {}

void PixelMetricAccumulator::add(const float* scores, const uint8_t* labels, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (std::isnan(scores[i]) || (labels[i] != kLabelTraversable && labels[i] != kLabelNonTraversable)) {
      ++ignored_;
      continue;
    }
    (labels[i] == kLabelTraversable ? pos_ : neg_)[static_cast<size_t>(h_.bin(scores[i]))]++;
  }
}

PixelMetrics PixelMetricAccumulator::compute() const {
  PixelMetrics m;
  m.ignored = ignored_;
  for (int b = 0; b < ScoreHistogram::kBins; ++b) {
    m.positives += pos_[static_cast<size_t>(b)];
    m.negatives += neg_[static_cast<size_t>(b)];
  }
  const double P = static_cast<double>(m.positives), N = static_cast<double>(m.negatives);
  if (P == 0 || N == 0) {
    // Undefined without both classes: report NaN rather than a number that looks real.
    m.auroc = m.max_f = m.ap = m.precision = m.recall = m.fpr = m.fnr = std::nan("");
    m.threshold = std::nan("");
    return m;
  }
  // Sweep the threshold down from above the top bin: after bin b, everything
  // in bins >= b is predicted traversable.
  double tp = 0, fp = 0, auc = 0, ap = 0, prev_recall = 0;
  double best_f = -1;
  for (int b = ScoreHistogram::kBins - 1; b >= 0; --b) {
    const double dp = static_cast<double>(pos_[static_cast<size_t>(b)]);
    const double dn = static_cast<double>(neg_[static_cast<size_t>(b)]);
    if (dp == 0 && dn == 0) continue;
    // ROC trapezoid over this bin's tied block.
    auc += (dn / N) * ((tp + dp / 2) / P);
    tp += dp;
    fp += dn;
    const double precision = tp / (tp + fp), recall = tp / P;
    ap += (recall - prev_recall) * precision;  // step-wise, as sklearn's average_precision_score
    prev_recall = recall;
    const double f = precision + recall > 0 ? 2 * precision * recall / (precision + recall) : 0;
    if (f > best_f) {
      best_f = f;
      m.threshold = h_.edge(b);
      m.precision = precision;
      m.recall = recall;
      m.fpr = fp / N;
      m.fnr = 1 - recall;
    }
  }
  m.auroc = auc;
  m.ap = ap;
  m.max_f = best_f;
  return m;
}

void PixelMetricAccumulator::pr_curve(std::vector<double>* recall, std::vector<double>* precision) const {
  recall->clear();
  precision->clear();
  double P = 0;
  for (uint64_t v : pos_) P += static_cast<double>(v);
  if (P == 0) return;
  double tp = 0, fp = 0;
  for (int b = ScoreHistogram::kBins - 1; b >= 0; --b) {
    const double dp = static_cast<double>(pos_[static_cast<size_t>(b)]), dn = static_cast<double>(neg_[static_cast<size_t>(b)]);
    if (dp == 0 && dn == 0) continue;
    tp += dp;
    fp += dn;
    recall->push_back(tp / P);
    precision->push_back(tp / (tp + fp));
  }
}

void PixelMetricAccumulator::densities(int bins, std::vector<double>* centres, std::vector<double>* pos,
                                       std::vector<double>* neg) const {
  bins = std::clamp(bins, 1, ScoreHistogram::kBins);
  centres->assign(static_cast<size_t>(bins), 0);
  pos->assign(static_cast<size_t>(bins), 0);
  neg->assign(static_cast<size_t>(bins), 0);
  double tp = 0, tn = 0;
  for (int b = 0; b < ScoreHistogram::kBins; ++b) {
    const size_t o = static_cast<size_t>(static_cast<int64_t>(b) * bins / ScoreHistogram::kBins);
    (*pos)[o] += static_cast<double>(pos_[static_cast<size_t>(b)]);
    (*neg)[o] += static_cast<double>(neg_[static_cast<size_t>(b)]);
    tp += static_cast<double>(pos_[static_cast<size_t>(b)]);
    tn += static_cast<double>(neg_[static_cast<size_t>(b)]);
  }
  for (int o = 0; o < bins; ++o) {
    (*centres)[static_cast<size_t>(o)] = h_.lo() + (o + 0.5) * (static_cast<double>(h_.hi()) - h_.lo()) / bins;
    if (tp > 0) (*pos)[static_cast<size_t>(o)] /= tp;
    if (tn > 0) (*neg)[static_cast<size_t>(o)] /= tn;
  }
}

ObjectFprAccumulator::ObjectFprAccumulator(ScoreHistogram h) : h_(h), count_(ScoreHistogram::kBins, 0) {}

void ObjectFprAccumulator::add(const float* scores, const uint8_t* mask, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    if (mask[i] == 0 || std::isnan(scores[i])) continue;
    ++count_[static_cast<size_t>(h_.bin(scores[i]))];
    ++total_;
  }
}

std::vector<FprPoint> ObjectFprAccumulator::curve(const std::vector<double>& thresholds) const {
  // above[b] = pixels in bins >= b.
  std::vector<uint64_t> above(ScoreHistogram::kBins + 1, 0);
  for (int b = ScoreHistogram::kBins - 1; b >= 0; --b)
    above[static_cast<size_t>(b)] = above[static_cast<size_t>(b) + 1] + count_[static_cast<size_t>(b)];
  std::vector<FprPoint> out;
  for (double t : thresholds) {
    int b = static_cast<int>(std::ceil((t - h_.lo()) * (ScoreHistogram::kBins / (static_cast<double>(h_.hi()) - h_.lo())) - 1e-9));
    b = std::clamp(b, 0, ScoreHistogram::kBins);
    const double fpr = total_ > 0 ? static_cast<double>(above[static_cast<size_t>(b)]) / static_cast<double>(total_) : std::nan("");
    out.push_back({b < ScoreHistogram::kBins ? h_.edge(b) : h_.hi(), fpr});
  }
  return out;
}

}  // namespace synet::eval
