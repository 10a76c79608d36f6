// Reads "score label" lines (label 1 traversable, 0 not) from stdin and
// prints the accumulator's metrics as `name value` lines, so an independent
// implementation (sklearn, in sklearn_oracle.py) can check them.
#include <cstdint>
#include <cstdio>
#include <vector>

#include "traversability_metrics.h"

int main() {
  std::vector<float> scores;
  std::vector<uint8_t> labels;
  float s = 0;
  int l = 0;
  while (std::scanf("%f %d", &s, &l) == 2) {
    scores.push_back(s);
    labels.push_back(static_cast<uint8_t>(l));
  }
  synet::eval::PixelMetricAccumulator acc;
  acc.add(scores.data(), labels.data(), scores.size());
  const synet::eval::PixelMetrics m = acc.compute();
  std::printf("auroc %.9f\nap %.9f\nmaxf %.9f\nthreshold %.9f\n", m.auroc, m.ap, m.max_f, m.threshold);
  return scores.empty() ? 1 : 0;
}
