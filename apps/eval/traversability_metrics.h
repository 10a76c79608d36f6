// The SyNeT paper's pixel metrics, accumulated over any number of images in
// bounded memory: AUROC, MaxF (max F1 over thresholds), AP, and precision,
// recall, FPR, FNR at the MaxF threshold. Positive = traversable; a higher
// score means more traversable.
//
// Scores go into fixed histograms (kBins bins over [lo, hi], values outside
// clamped to the end bins), one for positive and one for negative pixels.
// A threshold sweep over bin edges then gives every count; pixels inside one
// bin are tied (the ROC takes half credit for ties, exactly as the
// Mann-Whitney statistic does). With 8192 bins over the cosine range [-1, 1]
// the binning changes AUROC by < 1e-4 on our data.
//
// Object-centric FPR (the paper's annotation-free measure): inside the masks
// of inserted obstacles every pixel is non-traversable, so the FPR at
// threshold t is the fraction of those pixels scored >= t.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace synet::eval {

// Label values in ground-truth masks (docs/evaluation.md).
constexpr uint8_t kLabelNonTraversable = 0;
constexpr uint8_t kLabelTraversable = 1;
constexpr uint8_t kLabelIgnore = 255;

struct PixelMetrics {
  double auroc = 0, max_f = 0, ap = 0;
  double threshold = 0;  // the MaxF threshold: predicted traversable iff score >= threshold
  double precision = 0, recall = 0, fpr = 0, fnr = 0;
  uint64_t positives = 0, negatives = 0, ignored = 0;
};

class ScoreHistogram {
 public:
  static constexpr int kBins = 8192;
  explicit ScoreHistogram(float lo = -1.f, float hi = 1.f);
  int bin(float score) const;
  float lo() const { return lo_; }
  float hi() const { return hi_; }
  // Lower edge of bin b (scores in bin b are >= this).
  double edge(int b) const;

 private:
  float lo_, hi_;
  double scale_;
};

class PixelMetricAccumulator {
 public:
  explicit PixelMetricAccumulator(ScoreHistogram h = ScoreHistogram());
  // labels: kLabelTraversable, kLabelNonTraversable, kLabelIgnore (anything
  // else is counted as ignored too). NaN scores are ignored.
  void add(const float* scores, const uint8_t* labels, std::size_t n);
  PixelMetrics compute() const;
  // (recall, precision) at every occupied bin edge, threshold descending.
  void pr_curve(std::vector<double>* recall, std::vector<double>* precision) const;
  // Score densities (each sums to 1 over its bins) of traversable and
  // non-traversable pixels in `bins` equal bins over the histogram range;
  // centres gets the bin centres.
  void densities(int bins, std::vector<double>* centres, std::vector<double>* pos, std::vector<double>* neg) const;

 private:
  ScoreHistogram h_;
  std::vector<uint64_t> pos_, neg_;
  uint64_t ignored_ = 0;
};

struct FprPoint {
  double threshold, fpr;
};

class ObjectFprAccumulator {
 public:
  explicit ObjectFprAccumulator(ScoreHistogram h = ScoreHistogram());
  // mask != 0 marks an inserted negative object's pixel.
  void add(const float* scores, const uint8_t* object_mask, std::size_t n);
  uint64_t pixels() const { return total_; }
  // FPR at each threshold (ascending), thresholds snapped to bin edges.
  std::vector<FprPoint> curve(const std::vector<double>& thresholds) const;

 private:
  ScoreHistogram h_;
  std::vector<uint64_t> count_;
  uint64_t total_ = 0;
};

}  // namespace synet::eval
