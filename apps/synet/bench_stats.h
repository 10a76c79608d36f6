// Latency statistics of repeated runs, and the small JSON writing helpers the
// bench output needs (one object, no dependency on a JSON library).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace synet::cli {

struct LatencyStats {
  size_t runs = 0;
  double min_ms = 0, p50_ms = 0, p90_ms = 0, p99_ms = 0, max_ms = 0;
  double mean_ms = 0, sd_ms = 0;  // sd: sample standard deviation (n - 1)
  double fps = 0;                 // 1000 / mean
};

// Linear interpolation between closest ranks (numpy's default), so p50 of an
// even count is the midpoint and p99 of 20 runs is not simply the max.
double percentile(const std::vector<double>& sorted, double p);
LatencyStats compute_stats(std::vector<double> ms);

// Paired ratios for interleaved runs: a and b hold runs timed in blocks of
// `block` (block i of each within the same minute), and the ratio of their
// block i medians, for every block both have in full or in part, sums up
// how a / b moved over the run: a drift in machine speed cancels within a
// block, where one p50 over all runs against another does not.
struct BlockRatios {
  size_t count = 0;
  double median = 0, min = 0, max = 0;
};
BlockRatios block_ratios(const std::vector<double>& a, const std::vector<double>& b, int block);

// `s` as a JSON string literal, quotes included (node names may hold anything).
std::string json_string(std::string_view s);
// A finite number as JSON; NaN/inf (which JSON cannot hold) become null.
std::string json_number(double v);
// {"runs":..,"min_ms":..,...} without surrounding whitespace.
std::string stats_json(const LatencyStats& s);

// Peak resident set size of this process so far, in kB.
long peak_rss_kb();

}  // namespace synet::cli
