// What the robot computer tells the controller, and its encoding into CAN
// frames (layouts: firmware_bridge/decoder/sbp_protocol.h, the DBC file and
// docs/can-protocol.md).
//
// Encoding is split in two steps on purpose:
//  1. encode_*() fill a frame's payload (bytes 2..) and leave the counter and
//     CRC bytes zero. They are pure functions.
//  2. FrameSealer::seal() writes the rolling counter and the CRC when the
//     frame is actually handed to the bus. Frames a transmit queue drops
//     (a superseded grid, say) therefore never leave a gap in the counter;
//     the receiver's counter check sees real losses only.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

#include "sbp_protocol.h"
#include "synet/status.h"
#include "synet_bridge/can_frame.h"

namespace synet::can {

enum class GridLayout : uint8_t { kClassic = SBP_GRID_LAYOUT_CLASSIC, kFd = SBP_GRID_LAYOUT_FD };
enum class GridKind : uint8_t { kImage = SBP_GRID_KIND_IMAGE, kGround = SBP_GRID_KIND_GROUND };
enum class RuntimeState : uint8_t {
  kBoot = SBP_STATE_BOOT,
  kOk = SBP_STATE_OK,
  kStalled = SBP_STATE_STALLED,
  kFault = SBP_STATE_FAULT,
  kShutdown = SBP_STATE_SHUTDOWN,
};
const char* runtime_state_name(RuntimeState s);

// A grid in wire form: one value per cell, 0 (blocked) .. 14 (free), 15 invalid.
struct GridMessage {
  uint8_t rows = 0, cols = 0;
  GridKind kind = GridKind::kImage;
  uint16_t source_frame = 0;       // camera frame the grid was computed from
  std::span<const uint8_t> cells;  // rows * cols values, row-major, row 0 first
};

// A cell value as sent: a 0..15 traversability value (firmware_bridge/grid's
// format) is capped at 14, so 15 can mean "invalid"; an invalid cell is 15.
constexpr uint8_t wire_cell(uint8_t value, bool valid) {
  if (!valid) return SBP_CELL_INVALID;
  return value > SBP_CELL_MAX_TRAVERSABLE ? static_cast<uint8_t>(SBP_CELL_MAX_TRAVERSABLE) : value;
}

struct StopState {
  bool stop = true;           // fail-safe default
  uint8_t reasons = 0;        // SBP_STOP_* bits
  uint16_t source_frame = 0;  // camera frame the decision is based on
  float obstacle_m = -1.f;    // nearest blocked corridor cell, metres; < 0 or NaN = none/unknown
};

struct HeartbeatState {
  RuntimeState state = RuntimeState::kBoot;
  uint8_t faults = 0;            // SBP_FAULT_* (bits 0-6 = SafetyMonitor::fault_bits())
  uint8_t can_faults = 0;        // SBP_CANFAULT_*; BridgeTx ORs in the transport's own
  uint32_t frames = 0;           // frames processed (sent mod 256)
  float latency_ms = -1.f;       // last frame's capture-to-decision latency; < 0 = unknown
  uint32_t deadline_misses = 0;  // since start (sent mod 256)
  uint8_t model_id = 0;
};

CanFrame encode_command(const StopState& s);
CanFrame encode_heartbeat(const HeartbeatState& h);

// Frames (header included) a grid needs, 0 when it cannot be sent (empty, or
// more than SBP_GRID_MAX_FRAMES data frames).
size_t grid_frame_count(uint8_t rows, uint8_t cols, GridLayout layout);

// The header followed by the data frames in index order; `out` must hold
// grid_frame_count() frames. Returns the number written, or InvalidArgument
// (empty grid, cells.size() != rows * cols, a cell above 15, too many frames).
// `brs` sets the bit-rate switch on FD data frames.
Expected<size_t> encode_grid(const GridMessage& g, GridLayout layout, uint8_t seq, std::span<CanFrame> out,
                             bool brs = true);

// Rolling counters, one per bridge identifier, starting at 0.
class FrameSealer {
 public:
  // Writes the counter this ID sends next and the CRC into the frame.
  void seal(CanFrame& f) const;
  // Call after the sealed frame was accepted by the bus driver.
  void advance(uint32_t id);
  uint8_t next_counter(uint32_t id) const;

 private:
  static int slot(uint32_t id);
  uint8_t counters_[5] = {};
  uint8_t other_ = 0;  // shared by identifiers that are not the bridge's (tests only)
};

}  // namespace synet::can
