// Where `synet run` sends each frame's result: the grid, the STOP state and
// the heartbeat's fields. The CAN bridge implements this for a SocketCAN
// interface or a candump log; tests use a recording implementation.
#pragma once

#include <cstdint>

#include "grid.h"
#include "stop_decision.h"
#include "synet/status.h"

namespace synet::app {

struct Decision {
  uint64_t frame = 0;
  bool stop = false;
  bridge::StopReason reason = bridge::StopReason::kClear;
  uint16_t fault_bits = 0;
  float nearest_m = -1.f;
  double latency_ms = 0;
  uint32_t deadline_misses = 0;
  const bridge::Grid* grid = nullptr;  // null when the frame produced none (faults)
};

class DecisionOutput {
 public:
  virtual ~DecisionOutput() = default;
  // Called once per frame (and on camera stalls with grid == nullptr). STOP
  // must go out even when grid frames cannot.
  virtual Status publish(const Decision& d) = 0;
  // Faults the output itself sees (CAN bus-off, error-passive), for the monitor.
  virtual uint16_t output_faults() const { return 0; }
  virtual void close() {}
};

}  // namespace synet::app
