#include "stage_timer.h"

#include <algorithm>
#include <cstdio>

namespace synet::app {

namespace {
const char* const kNames[kStageCount] = {"wait for frame", "preprocess", "inference", "grid + stop", "publish",
                                         "frame total"};
}

StageTimer::StageTimer(size_t capacity) {
  for (auto& v : samples_) v.assign(capacity, 0.0);
}

void StageTimer::record(Stage s, double ms) {
  const size_t i = static_cast<size_t>(s);
  // A ring: past the capacity the newest samples replace the oldest.
  samples_[i][count_[i] % samples_[i].size()] = ms;
  ++count_[i];
  last_[i] = ms;
}

std::string StageTimer::table() const {
  std::string out = "  stage               frames     p50 ms     p90 ms     p99 ms     max ms\n";
  for (int s = 0; s < kStageCount; ++s) {
    const size_t n = std::min(count_[static_cast<size_t>(s)], samples_[static_cast<size_t>(s)].size());
    if (n == 0) continue;
    std::vector<double> v(samples_[static_cast<size_t>(s)].begin(),
                          samples_[static_cast<size_t>(s)].begin() + static_cast<long>(n));
    std::sort(v.begin(), v.end());
    auto pct = [&](double p) { return v[std::min(n - 1, static_cast<size_t>(p * static_cast<double>(n - 1) + 0.5))]; };
    char line[160];
    std::snprintf(line, sizeof line, "  %-18s %7zu %10.3f %10.3f %10.3f %10.3f\n", kNames[s], count_[static_cast<size_t>(s)],
                  pct(0.5), pct(0.9), pct(0.99), v.back());
    out += line;
  }
  return out;
}

}  // namespace synet::app
