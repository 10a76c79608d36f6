#include "safety_monitor.h"

#include <cmath>

namespace synet::bridge {

void SafetyMonitor::raise(uint16_t bits) {
  faults_ = static_cast<uint16_t>(faults_ | bits);
  recovering_ = cfg_.healthy_frames;
}

void SafetyMonitor::on_frame(const FrameReport& r) {
  ++frames_;
  uint16_t bits = 0;
  if (!(r.latency_ms <= cfg_.frame_budget_ms)) {  // NaN latency counts as a miss
    bits |= kFaultDeadline;
    ++deadline_misses_;
  }
  if (!r.output_finite) bits |= kFaultBadOutput;
  if (r.internal_error) bits |= kFaultInternal;
  // A frame arrived, so the camera is alive again.
  faults_ = static_cast<uint16_t>(faults_ & ~kFaultCameraStall);
  // Per-frame faults are this frame's only: the previous frame's clear now.
  faults_ = 0;
  if (bits != 0) {
    raise(bits);
    return;
  }
  if (recovering_ > 0) --recovering_;
}

void SafetyMonitor::on_camera(bool stalled) {
  if (stalled) raise(kFaultCameraStall);
}

void SafetyMonitor::set_external(uint16_t bits) { external_ = bits; }

}  // namespace synet::bridge
