#include "stop_decision.h"

#include <cmath>
#include <limits>

namespace synet::bridge {

int CorridorMask::count() const {
  int n = 0;
  for (uint8_t v : inside) n += v != 0;
  return n;
}

CorridorMask ground_corridor(const GroundGridConfig& grid, const CorridorConfig& c) {
  CorridorMask m;
  m.rows = grid.rows();
  m.cols = grid.cols();
  m.inside.assign(static_cast<size_t>(m.rows * m.cols), 0);
  m.distance_m.assign(static_cast<size_t>(m.rows * m.cols), std::numeric_limits<float>::quiet_NaN());
  const double half_cell = grid.cell_m / 2;
  for (int r = 0; r < m.rows; ++r) {
    const double x = grid.cell_center_x(r);
    // A cell counts when any part of it is within the stopping distance.
    if (x - half_cell > grid.x_min + c.stop_distance_m) continue;
    for (int col = 0; col < m.cols; ++col) {
      const double y = grid.cell_center_y(col);
      if (std::fabs(y) - half_cell >= c.half_width_m) continue;  // any overlap with the footprint
      const size_t i = static_cast<size_t>(r * m.cols + col);
      m.inside[i] = 1;
      m.distance_m[i] = static_cast<float>(std::max(0.0, x - half_cell));
    }
  }
  return m;
}

CorridorMask image_corridor(int rows, int cols, const CorridorConfig& c) {
  CorridorMask m;
  m.rows = rows;
  m.cols = cols;
  m.inside.assign(static_cast<size_t>(rows * cols), 0);
  m.distance_m.assign(static_cast<size_t>(rows * cols), std::numeric_limits<float>::quiet_NaN());
  const int c0 = static_cast<int>(std::floor(c.image_col_lo * cols));
  const int c1 = std::max(c0 + 1, static_cast<int>(std::ceil(c.image_col_hi * cols)));
  const int r0 = rows - std::max(1, static_cast<int>(std::ceil(c.image_rows_from_bottom * rows)));
  for (int r = std::max(0, r0); r < rows; ++r)
    for (int col = std::max(0, c0); col < std::min(cols, c1); ++col) m.inside[static_cast<size_t>(r * cols + col)] = 1;
  return m;
}

const char* stop_reason_name(StopReason r) {
  switch (r) {
    case StopReason::kClear: return "clear";
    case StopReason::kObstacle: return "obstacle";
    case StopReason::kNoView: return "no-view";
    case StopReason::kHolding: return "holding";
  }
  return "?";
}

StopDecision StopLogic::update(const Grid& grid, const CorridorMask& mask) {
  StopDecision d;
  if (grid.rows != mask.rows || grid.cols != mask.cols || mask.count() == 0) {
    stopped_ = true;
    clear_run_ = 0;
    d.stop = true;
    d.reason = StopReason::kNoView;
    return d;
  }
  const uint8_t threshold = stopped_ ? cfg_.clear_at_least : cfg_.blocked_below;
  float nearest = std::numeric_limits<float>::infinity();
  for (size_t i = 0; i < mask.inside.size(); ++i) {
    if (!mask.inside[i]) continue;
    if (!grid.valid[i]) {
      ++d.invalid_cells;
      continue;
    }
    if (grid.value[i] < threshold) {
      ++d.blocked_cells;
      if (std::isfinite(mask.distance_m[i])) nearest = std::min(nearest, mask.distance_m[i]);
    }
  }
  if (std::isfinite(nearest)) d.nearest_m = nearest;
  const bool blocked = d.blocked_cells >= cfg_.min_blocked_cells;
  const bool blind = static_cast<float>(d.invalid_cells) > cfg_.max_invalid_fraction * static_cast<float>(mask.count());
  if (blocked || blind) {
    stopped_ = true;
    clear_run_ = 0;
    d.stop = true;
    d.reason = blocked ? StopReason::kObstacle : StopReason::kNoView;
    return d;
  }
  if (stopped_ && ++clear_run_ < cfg_.clear_frames) {
    d.stop = true;
    d.reason = StopReason::kHolding;
    return d;
  }
  stopped_ = false;
  clear_run_ = 0;
  return d;
}

}  // namespace synet::bridge
