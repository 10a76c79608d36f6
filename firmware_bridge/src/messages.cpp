// Payload encoding of the bridge messages and the counter/CRC sealing.
#include "synet_bridge/messages.h"

#include <cmath>
#include <string>

#include "sbp_crc8.h"

namespace synet::can {
namespace {

// Rounds a non-negative value to 0..254; negative, NaN or >= 254.5 -> 255.
uint8_t byte_or_unknown(float v) {
  if (!(v >= 0.f)) return 255;
  const float r = std::round(v);
  return r >= 255.f ? uint8_t{255} : static_cast<uint8_t>(r);
}

}  // namespace

const char* runtime_state_name(RuntimeState s) {
  switch (s) {
    case RuntimeState::kBoot: return "BOOT";
    case RuntimeState::kOk: return "OK";
    case RuntimeState::kStalled: return "STALLED";
    case RuntimeState::kFault: return "FAULT";
    case RuntimeState::kShutdown: return "SHUTDOWN";
  }
  return "?";
}

CanFrame encode_command(const StopState& s) {
  CanFrame f;
  f.id = SBP_ID_COMMAND;
  f.len = SBP_LEN_COMMAND;
  f.data[SBP_CMD_OFF_COMMAND] = s.stop ? SBP_COMMAND_STOP : SBP_COMMAND_GO;
  f.data[SBP_CMD_OFF_REASONS] = s.reasons;
  sbp_put_u16(&f.data[SBP_CMD_OFF_SOURCE_FRAME], s.source_frame);
  f.data[SBP_CMD_OFF_OBSTACLE_DM] = byte_or_unknown(s.obstacle_m * 10.f);
  return f;
}

CanFrame encode_heartbeat(const HeartbeatState& h) {
  CanFrame f;
  f.id = SBP_ID_HEARTBEAT;
  f.len = SBP_LEN_HEARTBEAT;
  f.data[SBP_HB_OFF_STATE] = static_cast<uint8_t>((static_cast<uint8_t>(h.state) & SBP_STATE_MASK) |
                                                  (h.can_faults & SBP_CANFAULT_MASK));
  f.data[SBP_HB_OFF_FAULTS] = h.faults;
  f.data[SBP_HB_OFF_FRAME] = static_cast<uint8_t>(h.frames & 0xFFu);
  f.data[SBP_HB_OFF_LATENCY] = byte_or_unknown(h.latency_ms);
  f.data[SBP_HB_OFF_MISSES] = static_cast<uint8_t>(h.deadline_misses & 0xFFu);
  f.data[SBP_HB_OFF_MODEL] = h.model_id;
  return f;
}

size_t grid_frame_count(uint8_t rows, uint8_t cols, GridLayout layout) {
  const uint32_t cells = uint32_t{rows} * cols;
  const uint32_t data = sbp_grid_data_frames(cells, static_cast<unsigned>(layout));
  if (cells == 0 || data > SBP_GRID_MAX_FRAMES) return 0;
  return size_t{data} + 1;
}

Expected<size_t> encode_grid(const GridMessage& g, GridLayout layout, uint8_t seq, std::span<CanFrame> out,
                             bool brs) {
  const size_t cells = size_t{g.rows} * g.cols;
  const size_t total = grid_frame_count(g.rows, g.cols, layout);
  if (total == 0)
    return InvalidArgument("grid " + std::to_string(g.rows) + "x" + std::to_string(g.cols) +
                           " cannot be sent (empty, or more than 256 data frames)");
  if (g.cells.size() != cells)
    return InvalidArgument("grid " + std::to_string(g.rows) + "x" + std::to_string(g.cols) + " has " +
                           std::to_string(g.cells.size()) + " cell values");
  if (out.size() < total)
    return InvalidArgument("grid needs " + std::to_string(total) + " frames, buffer holds " +
                           std::to_string(out.size()));
  for (size_t i = 0; i < cells; ++i)
    if (g.cells[i] > 15)
      return InvalidArgument("grid cell " + std::to_string(i) + " = " + std::to_string(g.cells[i]) +
                             " (cells are 4-bit)");

  CanFrame& h = out[0];
  h = CanFrame{};
  h.id = SBP_ID_GRID_HEADER;
  h.len = SBP_LEN_GRID_HEADER;
  h.data[SBP_GH_OFF_SEQ] = seq;
  h.data[SBP_GH_OFF_ROWS] = g.rows;
  h.data[SBP_GH_OFF_COLS] = g.cols;
  h.data[SBP_GH_OFF_FORMAT] = SBP_GRID_FORMAT(static_cast<unsigned>(layout), static_cast<unsigned>(g.kind));
  sbp_put_u16(&h.data[SBP_GH_OFF_SOURCE_FRAME], g.source_frame);

  const bool fd = layout == GridLayout::kFd;
  const size_t per = fd ? SBP_GD_CELLS_FD : SBP_GD_CELLS_CLASSIC;
  for (size_t k = 1; k < total; ++k) {
    CanFrame& f = out[k];
    f = CanFrame{};
    f.id = fd ? SBP_ID_GRID_DATA_FD : SBP_ID_GRID_DATA;
    f.len = static_cast<uint8_t>(fd ? SBP_LEN_GRID_DATA_FD : SBP_LEN_GRID_DATA);
    f.fd = fd;
    f.fd_flags = fd && brs ? kFdBrs : 0;
    f.data[SBP_GD_OFF_SEQ] = seq;
    f.data[SBP_GD_OFF_INDEX] = static_cast<uint8_t>(k - 1);
    // Cells past the end of the grid are sent as invalid (0xF).
    for (size_t c = 0; c < per; ++c) {
      const size_t i = (k - 1) * per + c;
      const uint8_t v = i < cells ? g.cells[i] : uint8_t{SBP_CELL_INVALID};
      f.data[SBP_GD_OFF_CELLS + c / 2] |= static_cast<uint8_t>(v << ((c & 1) * 4));
    }
  }
  return total;
}

int FrameSealer::slot(uint32_t id) {
  switch (id) {
    case SBP_ID_COMMAND: return 0;
    case SBP_ID_HEARTBEAT: return 1;
    case SBP_ID_GRID_HEADER: return 2;
    case SBP_ID_GRID_DATA: return 3;
    case SBP_ID_GRID_DATA_FD: return 4;
    default: return -1;
  }
}

uint8_t FrameSealer::next_counter(uint32_t id) const {
  const int s = slot(id);
  return s < 0 ? other_ : counters_[s];
}

void FrameSealer::seal(CanFrame& f) const {
  if (f.len < 2) return;  // not a bridge frame: nothing to protect
  sbp_seal(f.id & kCanEffMask, f.data.data(), f.len, next_counter(f.id));
}

void FrameSealer::advance(uint32_t id) {
  const int s = slot(id);
  uint8_t& c = s < 0 ? other_ : counters_[s];
  c = static_cast<uint8_t>(c + 1);
}

}  // namespace synet::can
