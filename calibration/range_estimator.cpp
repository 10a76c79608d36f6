#include "range_estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace synet::calib {

Expected<RangeMethod> parse_range_method(const std::string& name) {
  if (name == "minmax") return RangeMethod::kMinMax;
  if (name == "percentile") return RangeMethod::kPercentile;
  if (name == "entropy") return RangeMethod::kEntropy;
  if (name == "mse") return RangeMethod::kMse;
  return InvalidArgument("unknown calibration method '" + name + "' (minmax, percentile, entropy, mse)");
}

const char* range_method_name(RangeMethod m) {
  switch (m) {
    case RangeMethod::kMinMax: return "minmax";
    case RangeMethod::kPercentile: return "percentile";
    case RangeMethod::kEntropy: return "entropy";
    case RangeMethod::kMse: return "mse";
  }
  return "?";
}

void TensorHistogram::observe_range(std::span<const float> x) {
  for (float v : x) {
    if (!std::isfinite(v)) {
      ++nonfinite_;
      continue;
    }
    if (!seen_) {
      min_ = max_ = v;
      seen_ = true;
    }
    min_ = std::min(min_, v);
    max_ = std::max(max_, v);
  }
}

void TensorHistogram::start_histogram() {
  const float amax = std::max(std::fabs(min_), std::fabs(max_));
  // A constant-zero tensor still gets a usable (tiny) bin width.
  width_ = amax > 0.f ? amax / kBins : std::numeric_limits<float>::min();
  bins_.assign(kBins, 0);
}

void TensorHistogram::observe(std::span<const float> x) {
  const float inv = 1.f / width_;
  for (float v : x) {
    if (!std::isfinite(v)) continue;  // counted in pass 1
    const float b = std::fabs(v) * inv;
    const int i = b >= static_cast<float>(kBins) ? kBins - 1 : static_cast<int>(b);
    ++bins_[static_cast<size_t>(i)];
  }
}

TensorHistogram TensorHistogram::from_bins(float min, float max, std::vector<uint64_t> bins) {
  TensorHistogram h;
  h.min_ = min;
  h.max_ = max;
  h.seen_ = true;
  h.start_histogram();
  h.bins_ = std::move(bins);
  h.bins_.resize(kBins, 0);
  return h;
}

namespace {

// Levels available to |x| (see the header).
int levels_for(const TensorHistogram& h) { return h.one_sided() ? 256 : 128; }

int percentile_bins(const TensorHistogram& h, double percentile) {
  uint64_t total = 0;
  for (uint64_t c : h.bins()) total += c;
  if (total == 0) return TensorHistogram::kBins;
  const double need = std::ceil(total * std::clamp(percentile, 0.0, 100.0) / 100.0);
  uint64_t acc = 0;
  for (int i = 0; i < TensorHistogram::kBins; ++i) {
    acc += h.bins()[static_cast<size_t>(i)];
    if (static_cast<double>(acc) >= need) return i + 1;
  }
  return TensorHistogram::kBins;
}

double kl_divergence_at(const std::vector<uint64_t>& bins, int i, int levels, std::vector<double>& p,
                        std::vector<double>& q) {
  p.assign(static_cast<size_t>(i), 0.0);
  q.assign(static_cast<size_t>(i), 0.0);
  double outliers = 0;
  for (size_t j = static_cast<size_t>(i); j < bins.size(); ++j) outliers += static_cast<double>(bins[j]);
  for (int j = 0; j < i; ++j) p[static_cast<size_t>(j)] = static_cast<double>(bins[static_cast<size_t>(j)]);
  p[static_cast<size_t>(i - 1)] += outliers;
  // Q: the clipped bins WITHOUT the outliers, merged into `levels` groups of
  // i / levels source bins (the last takes the remainder), each group's sum
  // spread evenly over the bins where P is non-empty.
  const double per_level = static_cast<double>(i) / levels;
  for (int l = 0; l < levels; ++l) {
    const int b0 = static_cast<int>(std::floor(l * per_level));
    const int b1 = l == levels - 1 ? i : static_cast<int>(std::floor((l + 1) * per_level));
    double sum = 0;
    int nonzero = 0;
    for (int j = b0; j < b1; ++j) {
      sum += static_cast<double>(bins[static_cast<size_t>(j)]);
      nonzero += p[static_cast<size_t>(j)] > 0;
    }
    if (nonzero == 0) continue;
    for (int j = b0; j < b1; ++j)
      if (p[static_cast<size_t>(j)] > 0) q[static_cast<size_t>(j)] = sum / nonzero;
  }
  double sp = 0, sq = 0;
  for (int j = 0; j < i; ++j) sp += p[static_cast<size_t>(j)], sq += q[static_cast<size_t>(j)];
  if (sp <= 0) return std::numeric_limits<double>::infinity();
  double kl = 0;
  for (int j = 0; j < i; ++j) {
    const double pj = p[static_cast<size_t>(j)] / sp;
    if (pj <= 0) continue;
    const double qj = sq > 0 ? std::max(q[static_cast<size_t>(j)] / sq, 1e-12) : 1e-12;
    kl += pj * std::log(pj / qj);
  }
  return kl;
}

int entropy_bins(const TensorHistogram& h) {
  const int levels = levels_for(h);
  std::vector<double> p, q;
  int best = TensorHistogram::kBins;
  double best_kl = std::numeric_limits<double>::infinity();
  for (int i = levels; i <= TensorHistogram::kBins; ++i) {
    const double kl = kl_divergence_at(h.bins(), i, levels, p, q);
    if (kl < best_kl) best_kl = kl, best = i;  // ties keep the smaller threshold
  }
  return best;
}

int mse_bins(const TensorHistogram& h) {
  const double w = h.bin_width();
  // Step for a threshold T: 255 steps over [0, T] one-sided, over [-T, T] otherwise.
  const double steps = h.one_sided() ? 255.0 : 127.5;
  int best = TensorHistogram::kBins;
  double best_err = std::numeric_limits<double>::infinity();
  for (int i = 1; i <= TensorHistogram::kBins; ++i) {
    const double t = i * w;
    const double step = t / steps;
    double err = 0;
    for (int j = 0; j < TensorHistogram::kBins; ++j) {
      const double c = static_cast<double>(h.bins()[static_cast<size_t>(j)]);
      if (c == 0) continue;
      const double centre = (j + 0.5) * w;
      err += j < i ? c * step * step / 12.0 : c * (centre - t) * (centre - t);
    }
    if (err < best_err) best_err = err, best = i;
  }
  return best;
}

}  // namespace

Range choose_range(const TensorHistogram& h, RangeMethod method, double percentile) {
  if (!h.seen()) return {0.f, 0.f};
  if (method == RangeMethod::kMinMax || h.bins().empty()) return {h.min(), h.max()};
  int bins = TensorHistogram::kBins;
  switch (method) {
    case RangeMethod::kPercentile: bins = percentile_bins(h, percentile); break;
    case RangeMethod::kEntropy: bins = entropy_bins(h); break;
    case RangeMethod::kMse: bins = mse_bins(h); break;
    case RangeMethod::kMinMax: break;
  }
  const float t = static_cast<float>(bins) * h.bin_width();
  return {std::max(h.min(), -t), std::min(h.max(), t)};
}

QuantParams uint8_params(Range r) {
  const float lo = std::min(r.lo, 0.f), hi = std::max(r.hi, 0.f);
  QuantParams q;
  if (!(hi - lo > 0.f)) return q;  // all zero: any scale represents it; keep 1
  q.scale = (hi - lo) / 255.f;
  q.zero_point = static_cast<int32_t>(std::clamp(std::nearbyint(-lo / q.scale), 0.f, 255.f));
  return q;
}

std::vector<float> int8_weight_scales(std::span<const float> w, int64_t channels) {
  std::vector<float> scales(static_cast<size_t>(std::max<int64_t>(channels, 0)), 1.f);
  if (channels <= 0 || w.empty()) return scales;
  const size_t per = w.size() / static_cast<size_t>(channels);
  for (size_t c = 0; c < scales.size(); ++c) {
    float amax = 0.f;
    for (size_t k = 0; k < per; ++k) amax = std::max(amax, std::fabs(w[c * per + k]));
    scales[c] = amax > 0.f ? amax / 127.f : 1.f;
  }
  return scales;
}

}  // namespace synet::calib
