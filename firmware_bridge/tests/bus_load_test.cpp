// Bus-load arithmetic (docs/can-protocol.md, "Bus load"): the formulas and
// every number the document quotes.
#include <gtest/gtest.h>

#include "synet_bridge/bus_load.h"

namespace synet::can {
namespace {

TEST(BusLoad, ClassicFrameBits) {
  // 47 + 8n, stuffing floor((34 + 8n - 1) / 4)
  EXPECT_EQ(classic_frame_bits(0), 47u);
  EXPECT_EQ(classic_stuff_bits_max(0), 8u);
  EXPECT_EQ(classic_frame_bits_worst(0), 55u);
  EXPECT_EQ(classic_frame_bits_worst(1), 65u);
  EXPECT_EQ(classic_frame_bits(8), 111u);
  EXPECT_EQ(classic_stuff_bits_max(8), 24u);
  EXPECT_EQ(classic_frame_bits_worst(8), 135u);
  // Independent check of the stuffing bound: a 34 + 8n bit region can hold at
  // most one stuff bit after the first 5 bits and then one per 4 (the stuff
  // bit starts the next run of equal bits).
  for (uint32_t n = 0; n <= 8; ++n) {
    const uint32_t region = 34 + 8 * n;
    uint32_t stuff = 0;
    for (uint32_t run = 5; run <= region; run += 4) ++stuff;  // after bit 5, 9, 13, ...
    EXPECT_EQ(classic_stuff_bits_max(n), stuff) << n;
  }
}

TEST(BusLoad, ClassicTimes) {
  const BusRates bus;  // 500 kbit/s
  EXPECT_DOUBLE_EQ(classic_frame_seconds(8, bus), 270e-6);
  // 16x16 at 4 bits: 32 data frames + header = 33 x 135 bits.
  EXPECT_DOUBLE_EQ(grid_seconds(16, 16, GridLayout::kClassic, bus), 33 * 270e-6);
  EXPECT_DOUBLE_EQ(grid_seconds(24, 32, GridLayout::kClassic, bus), 97 * 270e-6);
}

TEST(BusLoad, DocumentedTable) {
  const BusRates bus;
  // Grids alone at 10 Hz.
  EXPECT_NEAR(bridge_bus_load(12, 16, GridLayout::kClassic, 10, 0, 0, bus), 0.0675, 1e-9);
  EXPECT_NEAR(bridge_bus_load(16, 16, GridLayout::kClassic, 10, 0, 0, bus), 0.0891, 1e-9);
  EXPECT_NEAR(bridge_bus_load(32, 32, GridLayout::kClassic, 10, 0, 0, bus), 0.3483, 1e-9);
  EXPECT_NEAR(bridge_bus_load(24, 32, GridLayout::kClassic, 20, 0, 0, bus), 0.5238, 1e-9);
  EXPECT_NEAR(bridge_bus_load(24, 32, GridLayout::kClassic, 10, 0, 0, bus), 0.2619, 1e-9);
  // With a 20 Hz heartbeat and a 10 Hz command.
  EXPECT_NEAR(bridge_bus_load(16, 16, GridLayout::kClassic, 10, 20, 10, bus), 0.0972, 1e-9);
  EXPECT_NEAR(bridge_bus_load(24, 32, GridLayout::kClassic, 10, 20, 10, bus), 0.2700, 1e-9);
  EXPECT_NEAR(bridge_bus_load(16, 16, GridLayout::kClassic, 20, 20, 20, bus), 0.1890, 1e-9);
  // A useful grid at >= 10 Hz fits a 500 kbit/s classic bus with room to spare.
  EXPECT_LT(bridge_bus_load(24, 32, GridLayout::kClassic, 10, 20, 10, bus), 0.30);
  // Heartbeat + command alone: 30 x 135 bits/s.
  EXPECT_NEAR(bridge_bus_load(16, 16, GridLayout::kClassic, 0, 20, 10, bus), 30 * 135 / 500e3, 1e-12);
}

TEST(BusLoad, FdFrameBits) {
  const FdFrameBits f64 = fd_frame_bits_worst(64);
  EXPECT_EQ(f64.nominal, 34u);
  // 5 + 512 data + floor(533/4) = 133 stuff + 4 + 21 CRC + 7 fixed stuff bits
  EXPECT_EQ(f64.data, 682u);
  const FdFrameBits f8 = fd_frame_bits_worst(8);
  EXPECT_EQ(f8.data, 5u + 64 + 21 + 4 + 17 + 6);
  const BusRates bus;  // 500 kbit/s / 2 Mbit/s
  EXPECT_NEAR(fd_frame_seconds(64, bus), 68e-6 + 341e-6, 1e-12);
  // 24x32 FD: 7 data frames (120 cells each) + a classic header.
  EXPECT_NEAR(grid_seconds(24, 32, GridLayout::kFd, bus), 270e-6 + 7 * 409e-6, 1e-12);
  EXPECT_NEAR(bridge_bus_load(24, 32, GridLayout::kFd, 10, 20, 10, bus), 0.03943, 1e-9);
  EXPECT_NEAR(grid_seconds(64, 64, GridLayout::kFd, bus), 14.585e-3, 1e-12);
  EXPECT_NEAR(bridge_bus_load(16, 16, GridLayout::kFd, 10, 20, 10, bus), 0.02307, 1e-9);
}

}  // namespace
}  // namespace synet::can
