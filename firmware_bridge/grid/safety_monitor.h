// Fail-safe supervision of the perception loop. Any fault — a frame that
// missed its deadline, a camera that stopped delivering, a NaN/Inf in the
// model output, an internal error — forces STOP, and the STOP holds until
// `healthy_frames` consecutive frames have come through with no fault. The
// monitor only keeps state; the pipeline feeds it and reads force_stop()
// before sending each decision, and the heartbeat reports fault_bits().
#pragma once

#include <cstdint>

namespace synet::bridge {

enum FaultBit : uint16_t {
  kFaultDeadline = 1u << 0,     // last frame exceeded the budget
  kFaultCameraStall = 1u << 1,  // no new frame within camera_timeout_ms
  kFaultBadOutput = 1u << 2,    // NaN / Inf in the score map
  kFaultInternal = 1u << 3,     // inference or preprocessing returned an error
  kFaultNoView = 1u << 4,       // corridor not visible (set by the stop logic's reason)
  kFaultCanBus = 1u << 5,       // CAN error frames: bus-off / error-passive (set by the transport)
  kFaultRecovering = 1u << 6,   // faults cleared, waiting for healthy_frames
};

struct SafetyConfig {
  double frame_budget_ms = 100.0;
  double camera_timeout_ms = 500.0;
  int healthy_frames = 5;
};

struct FrameReport {
  double latency_ms = 0;  // capture timestamp to decision
  bool output_finite = true;
  bool internal_error = false;
};

class SafetyMonitor {
 public:
  explicit SafetyMonitor(const SafetyConfig& c) : cfg_(c) {}
  void on_frame(const FrameReport& r);
  // Called by the loop whenever it waits for a frame: stalled = no new frame
  // for longer than camera_timeout_ms.
  void on_camera(bool stalled);
  // Faults owned by others (CAN bus state) that also demand STOP.
  void set_external(uint16_t bits);

  bool force_stop() const { return (faults_ | external_) != 0 || recovering_ > 0; }
  uint16_t fault_bits() const {
    return static_cast<uint16_t>(faults_ | external_ | (recovering_ > 0 ? kFaultRecovering : 0));
  }
  uint32_t deadline_misses() const { return deadline_misses_; }
  uint32_t frames() const { return frames_; }
  const SafetyConfig& config() const { return cfg_; }

 private:
  void raise(uint16_t bits);
  SafetyConfig cfg_;
  uint16_t faults_ = 0;    // current, cleared by a healthy frame
  uint16_t external_ = 0;  // as last set
  int recovering_ = 0;     // healthy frames still needed
  uint32_t deadline_misses_ = 0;
  uint32_t frames_ = 0;
};

}  // namespace synet::bridge
