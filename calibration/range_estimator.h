// Activation ranges for INT8 calibration: what each tensor's values look like
// over the calibration images, and the clipping range each method picks.
//
// Two passes over the images (exact, no re-binning): pass 1 records min and
// max; pass 2 fills a 2048-bin histogram of |x| over [0, max|x|]. A tensor is
// one-sided when its minimum is >= 0 (after ReLU): it is quantized to uint8
// with zero point 0 over [0, T], 256 levels. Otherwise the range is
// [max(min, -T), min(max, T)], with T chosen for |x| against 128 levels per
// sign, as TensorRT does for int8.
//
// Methods (T is always an upper bin edge, i * bin_width):
//   minmax      the observed [min, max]
//   percentile  the smallest T holding `percentile` % of all |x| (default 99.99)
//   entropy     TensorRT's: for i = levels .. 2048, P = bins[0, i) with the
//               outliers (bins >= i) added to bin i-1; Q = bins[0, i) without
//               them, merged into `levels` equal groups, each group's sum spread
//               evenly over the bins where P is non-empty; T = i * width for the
//               i of least KL(P || Q) (ties: the smaller). Q bins that are
//               empty where P is not count as 1e-12.
//   mse         the T of least expected squared error: bins up to T cost
//               Δ²/12 each (Δ = quantization step for that T), bins beyond
//               cost (centre - T)² (clipping); candidates i = 1 .. 2048.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "synet/status.h"

namespace synet::calib {

enum class RangeMethod { kMinMax, kPercentile, kEntropy, kMse };

// "minmax" | "percentile" | "entropy" | "mse".
Expected<RangeMethod> parse_range_method(const std::string& name);
const char* range_method_name(RangeMethod m);

struct Range {
  float lo = 0.f, hi = 0.f;
};

class TensorHistogram {
 public:
  static constexpr int kBins = 2048;

  // Pass 1. Non-finite values are counted, never binned.
  void observe_range(std::span<const float> x);
  // Between the passes: fixes the bin width from max|x|.
  void start_histogram();
  // Pass 2 (values beyond pass 1's range go to the last bin).
  void observe(std::span<const float> x);

  float min() const { return min_; }
  float max() const { return max_; }
  bool seen() const { return seen_; }
  bool one_sided() const { return min_ >= 0.f; }
  uint64_t nonfinite() const { return nonfinite_; }
  float bin_width() const { return width_; }
  const std::vector<uint64_t>& bins() const { return bins_; }
  // For tests: a histogram given bin by bin.
  static TensorHistogram from_bins(float min, float max, std::vector<uint64_t> bins);

 private:
  float min_ = 0.f, max_ = 0.f, width_ = 0.f;
  bool seen_ = false;
  uint64_t nonfinite_ = 0;
  std::vector<uint64_t> bins_;
};

// The clipping range `method` picks for this tensor (needs pass 2 except for minmax).
Range choose_range(const TensorHistogram& h, RangeMethod method, double percentile = 99.99);

// uint8 quantization of a range: real = scale * (q - zero_point). The range is
// widened to contain 0 so that 0 (padding, ReLU) is exact; zero_point in [0, 255].
struct QuantParams {
  float scale = 1.f;
  int32_t zero_point = 0;
};
QuantParams uint8_params(Range r);

// Symmetric int8 weight scales, one per output channel (weights [channels, ...]):
// max|w| / 127. An all-zero channel gets scale 1, not 0 (a zero scale would
// divide by zero in requantisation).
std::vector<float> int8_weight_scales(std::span<const float> w, int64_t channels);

}  // namespace synet::calib
