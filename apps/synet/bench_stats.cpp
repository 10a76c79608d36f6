#include "bench_stats.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace synet::cli {

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  double idx = p / 100.0 * static_cast<double>(sorted.size() - 1);
  auto lo = static_cast<size_t>(std::floor(idx));
  size_t hi = std::min(sorted.size() - 1, lo + 1);
  double frac = idx - static_cast<double>(lo);
  return sorted[lo] * (1 - frac) + sorted[hi] * frac;
}

LatencyStats compute_stats(std::vector<double> ms) {
  LatencyStats s;
  s.runs = ms.size();
  if (ms.empty()) return s;
  double mean = 0;
  for (double v : ms) mean += v;
  mean /= static_cast<double>(ms.size());
  double var = 0;
  for (double v : ms) var += (v - mean) * (v - mean);
  std::sort(ms.begin(), ms.end());
  s.min_ms = ms.front();
  s.p50_ms = percentile(ms, 50);
  s.p90_ms = percentile(ms, 90);
  s.p99_ms = percentile(ms, 99);
  s.max_ms = ms.back();
  s.mean_ms = mean;
  s.sd_ms = ms.size() > 1 ? std::sqrt(var / static_cast<double>(ms.size() - 1)) : 0.0;
  s.fps = mean > 0 ? 1000.0 / mean : 0.0;
  return s;
}

BlockRatios block_ratios(const std::vector<double>& a, const std::vector<double>& b, int block) {
  BlockRatios out;
  if (block < 1) return out;
  std::vector<double> ratios;
  const size_t n = std::min(a.size(), b.size()), step = static_cast<size_t>(block);
  for (size_t i = 0; i < n; i += step) {
    const size_t e = std::min(n, i + step);
    std::vector<double> x(a.begin() + static_cast<std::ptrdiff_t>(i), a.begin() + static_cast<std::ptrdiff_t>(e));
    std::vector<double> y(b.begin() + static_cast<std::ptrdiff_t>(i), b.begin() + static_cast<std::ptrdiff_t>(e));
    std::sort(x.begin(), x.end());
    std::sort(y.begin(), y.end());
    const double den = percentile(y, 50);
    if (den > 0) ratios.push_back(percentile(x, 50) / den);
  }
  if (ratios.empty()) return out;
  std::sort(ratios.begin(), ratios.end());
  out.count = ratios.size();
  out.median = percentile(ratios, 50);
  out.min = ratios.front();
  out.max = ratios.back();
  return out;
}

std::string json_string(std::string_view s) {
  std::string out = "\"";
  for (char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string stats_json(const LatencyStats& s) {
  return "{\"runs\":" + std::to_string(s.runs) + ",\"min_ms\":" + json_number(s.min_ms) +
         ",\"p50_ms\":" + json_number(s.p50_ms) + ",\"p90_ms\":" + json_number(s.p90_ms) +
         ",\"p99_ms\":" + json_number(s.p99_ms) + ",\"max_ms\":" + json_number(s.max_ms) +
         ",\"mean_ms\":" + json_number(s.mean_ms) + ",\"sd_ms\":" + json_number(s.sd_ms) +
         ",\"fps\":" + json_number(s.fps) + "}";
}

long peak_rss_kb() {
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

}  // namespace synet::cli
