// Per-stage latency of the pipeline (capture age, preprocess, inference,
// grid, publish, total), kept in preallocated buffers so recording in the
// loop never allocates; printed as a table at exit.
#pragma once

#include <array>
#include <cstddef>
#include <string>
#include <vector>

namespace synet::app {

enum Stage : int { kStageWait, kStagePreprocess, kStageInference, kStageGrid, kStagePublish, kStageTotal, kStageCount };

class StageTimer {
 public:
  explicit StageTimer(size_t capacity = 1 << 16);
  void record(Stage s, double ms);
  // "stage  n  p50  p90  p99  max" lines.
  std::string table() const;
  double last(Stage s) const { return last_[static_cast<size_t>(s)]; }

 private:
  std::array<std::vector<double>, kStageCount> samples_;
  std::array<size_t, kStageCount> count_{};
  std::array<double, kStageCount> last_{};
};

}  // namespace synet::app
