// Fault injection into the safety monitor: deadline misses, camera stalls,
// bad output and internal errors each force STOP until N healthy frames.
#include <gtest/gtest.h>

#include <limits>

#include "safety_monitor.h"

namespace synet::bridge {
namespace {

SafetyConfig cfg() {
  SafetyConfig c;
  c.frame_budget_ms = 50;
  c.healthy_frames = 3;
  return c;
}

FrameReport ok_frame() { return FrameReport{10.0, true, false}; }

void expect_recovers_after(SafetyMonitor& m, int n) {
  for (int i = 0; i < n - 1; ++i) {
    m.on_frame(ok_frame());
    EXPECT_TRUE(m.force_stop()) << "released after " << i + 1 << " healthy frames";
    EXPECT_TRUE(m.fault_bits() & kFaultRecovering);
  }
  m.on_frame(ok_frame());
  EXPECT_FALSE(m.force_stop());
  EXPECT_EQ(m.fault_bits(), 0);
}

TEST(SafetyMonitor, HealthyStreamNeverStops) {
  SafetyMonitor m(cfg());
  for (int i = 0; i < 100; ++i) {
    m.on_frame(ok_frame());
    m.on_camera(false);
    ASSERT_FALSE(m.force_stop());
  }
  EXPECT_EQ(m.deadline_misses(), 0u);
}

TEST(SafetyMonitor, DeadlineMissStopsAndCounts) {
  SafetyMonitor m(cfg());
  m.on_frame(ok_frame());
  m.on_frame(FrameReport{75.0, true, false});
  EXPECT_TRUE(m.force_stop());
  EXPECT_TRUE(m.fault_bits() & kFaultDeadline);
  EXPECT_EQ(m.deadline_misses(), 1u);
  m.on_frame(FrameReport{std::numeric_limits<double>::quiet_NaN(), true, false});
  EXPECT_EQ(m.deadline_misses(), 2u);
  expect_recovers_after(m, 3);
}

TEST(SafetyMonitor, BadOutputAndInternalErrors) {
  SafetyMonitor m(cfg());
  m.on_frame(FrameReport{10.0, false, false});
  EXPECT_TRUE(m.fault_bits() & kFaultBadOutput);
  expect_recovers_after(m, 3);
  m.on_frame(FrameReport{10.0, true, true});
  EXPECT_TRUE(m.fault_bits() & kFaultInternal);
  // A second fault while recovering restarts the count.
  m.on_frame(ok_frame());
  m.on_frame(FrameReport{10.0, false, false});
  expect_recovers_after(m, 3);
}

TEST(SafetyMonitor, CameraStallHoldsUntilFramesReturn) {
  SafetyMonitor m(cfg());
  m.on_frame(ok_frame());
  m.on_camera(true);
  EXPECT_TRUE(m.force_stop());
  EXPECT_TRUE(m.fault_bits() & kFaultCameraStall);
  m.on_camera(true);
  EXPECT_TRUE(m.force_stop());
  // Frames again: the stall bit clears at once, STOP holds for N frames.
  m.on_frame(ok_frame());
  EXPECT_FALSE(m.fault_bits() & kFaultCameraStall);
  EXPECT_TRUE(m.force_stop());
  m.on_frame(ok_frame());
  m.on_frame(ok_frame());
  EXPECT_FALSE(m.force_stop());
}

TEST(SafetyMonitor, ExternalFaultsStopWhileSet) {
  SafetyMonitor m(cfg());
  m.set_external(kFaultCanBus);
  m.on_frame(ok_frame());
  EXPECT_TRUE(m.force_stop());
  EXPECT_TRUE(m.fault_bits() & kFaultCanBus);
  m.set_external(0);
  EXPECT_FALSE(m.force_stop());
}

}  // namespace
}  // namespace synet::bridge
