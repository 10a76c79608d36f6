// Worst-case bus time of the bridge's frames (docs/can-protocol.md, "Bus
// load"). All frames use 11-bit identifiers.
//
// Classic CAN, n data bytes:
//   47 + 8n bits without stuffing: SOF 1, ID 11, RTR 1, IDE 1, r0 1, DLC 4,
//   data 8n, CRC 15, CRC delimiter 1, ACK slot + delimiter 2, EOF 7, IFS 3.
//   Stuffing covers the 34 + 8n bits from SOF to the end of the CRC; the
//   worst case inserts one bit after the first 5 and then one per 4 bits:
//   floor((34 + 8n - 1) / 4). n = 8: 111 + 24 = 135 bits = 270 us at 500 kbit/s.
//
// CAN FD with bit-rate switch, n data bytes (an upper bound):
//   nominal rate: SOF, ID 11, RRS, IDE, FDF, res, BRS = 17 bits with at most
//     floor((17 - 1) / 4) = 4 stuff bits, and CRC delimiter, ACK slot, ACK
//     delimiter, EOF 7, IFS 3 = 13 bits: 34 bits;
//   data rate: ESI 1, DLC 4, data 8n; dynamic stuff bits over SOF..data,
//     at most floor((22 + 8n - 1) / 4) (all counted at the data rate, which
//     over-counts the <= 4 of the arbitration field); stuff count 4 and CRC
//     17 (n <= 16) or 21 bits with fixed stuff bits 1 + floor((3 + crc) / 4).
#pragma once

#include <cstdint>

#include "sbp_protocol.h"
#include "synet_bridge/messages.h"

namespace synet::can {

constexpr uint32_t classic_frame_bits(uint32_t n) { return 47 + 8 * n; }
constexpr uint32_t classic_stuff_bits_max(uint32_t n) { return (34 + 8 * n - 1) / 4; }
constexpr uint32_t classic_frame_bits_worst(uint32_t n) { return classic_frame_bits(n) + classic_stuff_bits_max(n); }

struct FdFrameBits {
  uint32_t nominal;  // bits at the nominal (arbitration) rate
  uint32_t data;     // bits at the data rate
};
constexpr FdFrameBits fd_frame_bits_worst(uint32_t n) {
  const uint32_t crc = n <= 16 ? 17 : 21;
  const uint32_t fixed_stuff = 1 + (3 + crc) / 4;
  const uint32_t dynamic_stuff = (22 + 8 * n - 1) / 4;
  return {17 + 4 + 13, 5 + 8 * n + dynamic_stuff + 4 + crc + fixed_stuff};
}

struct BusRates {
  double nominal_bps = 500e3;
  double data_bps = 2e6;  // CAN FD data phase
};

constexpr double classic_frame_seconds(uint32_t n, const BusRates& b) {
  return classic_frame_bits_worst(n) / b.nominal_bps;
}
constexpr double fd_frame_seconds(uint32_t n, const BusRates& b) {
  const FdFrameBits f = fd_frame_bits_worst(n);
  return f.nominal / b.nominal_bps + f.data / b.data_bps;
}

// Bus time of one grid: the header (always a classic 8-byte frame) and its
// data frames (always full length).
constexpr double grid_seconds(uint32_t rows, uint32_t cols, GridLayout layout, const BusRates& b) {
  const uint32_t per = layout == GridLayout::kFd ? SBP_GD_CELLS_FD : SBP_GD_CELLS_CLASSIC;
  const uint32_t frames = (rows * cols + per - 1) / per;  // sbp_grid_data_frames(), constexpr
  const double data = layout == GridLayout::kFd ? fd_frame_seconds(SBP_LEN_GRID_DATA_FD, b)
                                                : classic_frame_seconds(SBP_LEN_GRID_DATA, b);
  return classic_frame_seconds(SBP_LEN_GRID_HEADER, b) + frames * data;
}

// Fraction of bus time (0..1) taken by the bridge: grids, heartbeats and
// commands at the given rates, every frame at its worst-case length.
constexpr double bridge_bus_load(uint32_t rows, uint32_t cols, GridLayout layout, double grid_hz,
                                 double heartbeat_hz, double command_hz, const BusRates& b = {}) {
  return grid_hz * grid_seconds(rows, cols, layout, b) +
         (heartbeat_hz + command_hz) * classic_frame_seconds(8, b);
}

}  // namespace synet::can
