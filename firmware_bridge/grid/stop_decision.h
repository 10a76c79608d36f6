// The STOP decision: is anything non-traversable inside the robot's
// corridor within the stopping distance? With hysteresis so a cell whose
// score hovers at the threshold cannot make the output chatter:
//  - a cell is blocked when its value < blocked_below; once STOP is on, it
//    only counts as clear again at >= clear_at_least (two thresholds);
//  - STOP turns on in the first frame that sees min_blocked_cells blocked
//    cells (no delay: safety first) and turns off only after clear_frames
//    consecutive clear frames;
//  - too many invalid (unseen) corridor cells is also a STOP: the robot must
//    not drive where it cannot see.
#pragma once

#include <cstdint>
#include <vector>

#include "grid.h"
#include "ground_projection.h"

namespace synet::bridge {

struct CorridorConfig {
  double half_width_m = 0.4;     // robot half width plus margin
  double stop_distance_m = 1.5;  // from the nearest grid row
  uint8_t blocked_below = 6;
  uint8_t clear_at_least = 9;
  int min_blocked_cells = 1;
  int clear_frames = 3;
  float max_invalid_fraction = 0.5f;
  // Image-grid corridor (no camera model): columns [col_lo, col_hi) as a
  // fraction of the width, rows from the bottom as a fraction of the height.
  float image_col_lo = 0.3f, image_col_hi = 0.7f, image_rows_from_bottom = 0.4f;
};

// Which cells of a grid are in the corridor, and how far ahead each is
// (metres; NaN for an image grid, which has no metric distance).
struct CorridorMask {
  int rows = 0, cols = 0;
  std::vector<uint8_t> inside;
  std::vector<float> distance_m;
  int count() const;
};

CorridorMask ground_corridor(const GroundGridConfig& grid, const CorridorConfig& c);
CorridorMask image_corridor(int rows, int cols, const CorridorConfig& c);

enum class StopReason : uint8_t { kClear = 0, kObstacle = 1, kNoView = 2, kHolding = 3 };
const char* stop_reason_name(StopReason r);

struct StopDecision {
  bool stop = false;
  StopReason reason = StopReason::kClear;
  int blocked_cells = 0;
  int invalid_cells = 0;
  float nearest_m = -1.f;  // nearest blocked cell, metres; -1 when none / not metric
};

class StopLogic {
 public:
  explicit StopLogic(const CorridorConfig& c) : cfg_(c) {}
  // One frame. grid and mask must have the same size (else: STOP, no view).
  StopDecision update(const Grid& grid, const CorridorMask& mask);
  bool stopped() const { return stopped_; }
  void reset() {
    stopped_ = false;
    clear_run_ = 0;
  }

 private:
  CorridorConfig cfg_;
  bool stopped_ = false;
  int clear_run_ = 0;
};

}  // namespace synet::bridge
