// Transmit policy: priorities, what is retried, what is dropped, counters.
#include <gtest/gtest.h>

#include <vector>

#include "sbd_decoder.h"
#include "synet_bridge/tx_queue.h"
#include "test_util.h"

namespace synet::can {
namespace {

using test::FakeTransport;

CanFrame command(bool stop, uint16_t frame) {
  StopState s;
  s.stop = stop;
  s.source_frame = frame;
  return encode_command(s);
}

std::vector<CanFrame> grid(uint16_t source, int rows = 4, int cols = 4) {
  std::vector<uint8_t> cells(static_cast<size_t>(rows * cols), 3);
  std::vector<CanFrame> out(grid_frame_count(static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), GridLayout::kClassic));
  EXPECT_TRUE(encode_grid({static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), GridKind::kImage, source, cells},
                          GridLayout::kClassic, static_cast<uint8_t>(source), out)
                  .ok());
  return out;
}

TEST(TxQueue, CommandsThenHeartbeatThenGrid) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  q.push_grid(grid(1), 0);
  q.push_heartbeat(encode_heartbeat({}), 0);
  q.push_command(command(true, 1), true, 0);
  EXPECT_EQ(q.pending(), 3u + 2u);
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kIdle);
  ASSERT_EQ(t.written.size(), 5u);
  EXPECT_EQ(t.written[0].id, SBP_ID_COMMAND);
  EXPECT_EQ(t.written[1].id, SBP_ID_HEARTBEAT);
  EXPECT_EQ(t.written[2].id, SBP_ID_GRID_HEADER);
  EXPECT_TRUE(q.empty());
  EXPECT_EQ(q.counters().sent, 5u);
}

TEST(TxQueue, FramesAreSealedAtWriteTime) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  for (int i = 0; i < 3; ++i) q.push_heartbeat(encode_heartbeat({}), 0);  // two superseded
  q.pump(t, s, 0);
  ASSERT_EQ(t.written.size(), 1u);
  EXPECT_EQ(t.written[0].data[1], 0);  // no counter gap for the dropped ones
  EXPECT_EQ(q.counters().heartbeats_superseded, 2u);
  q.push_heartbeat(encode_heartbeat({}), 0);
  q.pump(t, s, 0);
  EXPECT_EQ(t.written[1].data[1], 1);
  EXPECT_EQ(t.written[1].data[0], sbp_message_crc(SBP_ID_HEARTBEAT, t.written[1].data.data(), 8));
}

TEST(TxQueue, RetriesKeepTheFrameAndTheCounter) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  q.push_command(command(true, 1), true, 0);
  t.script = {WriteResult::kNoBuffers};
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kBackoff);
  t.script = {WriteResult::kWouldBlock};
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kBlocked);
  EXPECT_EQ(q.pending_commands(), 1u);
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kIdle);
  ASSERT_EQ(t.written.size(), 1u);
  EXPECT_EQ(t.written[0].data[1], 0);
  EXPECT_EQ(q.counters().retries, 2u);
}

TEST(TxQueue, AStopIsNeverDroppedGoIsSuperseded) {
  TxQueue q(TxQueueOptions{4, 200'000});
  FakeTransport t;
  FrameSealer s;
  q.push_command(command(false, 1), false, 0);
  q.push_command(command(true, 2), true, 0);   // the GO before it is obsolete
  q.push_command(command(false, 3), false, 0);
  q.push_command(command(false, 4), false, 0);  // supersedes GO 3
  EXPECT_EQ(q.pending_commands(), 2u);
  EXPECT_EQ(q.counters().commands_superseded, 2u);
  // Fill with STOPs beyond the capacity: the oldest STOP gives way, a newer one stays.
  for (uint16_t f = 10; f < 16; ++f) q.push_command(command(true, f), true, 0);
  EXPECT_EQ(q.pending_commands(), 4u);
  q.pump(t, s, 0);
  ASSERT_EQ(t.written.size(), 4u);
  for (const CanFrame& f : t.written) EXPECT_EQ(f.data[SBP_CMD_OFF_COMMAND], SBP_COMMAND_STOP);
  EXPECT_EQ(sbp_get_u16(&t.written.back().data[SBP_CMD_OFF_SOURCE_FRAME]), 15);
  EXPECT_NE(q.last_drop_us(), INT64_MIN / 4);
}

TEST(TxQueue, GoAfterStopsKeepsTheStopsAheadOfIt) {
  TxQueue q(TxQueueOptions{2, 200'000});
  FakeTransport t;
  FrameSealer s;
  q.push_command(command(true, 1), true, 0);
  q.push_command(command(true, 2), true, 0);
  q.push_command(command(false, 3), false, 0);  // full of STOPs: STOP 1 gives way
  q.pump(t, s, 0);
  ASSERT_EQ(t.written.size(), 2u);
  EXPECT_EQ(t.written[0].data[SBP_CMD_OFF_COMMAND], SBP_COMMAND_STOP);
  EXPECT_EQ(t.written[1].data[SBP_CMD_OFF_COMMAND], SBP_COMMAND_GO);
}

TEST(TxQueue, NewGridReplacesTheUnsentRestOfTheOld) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  q.push_grid(grid(1), 0);  // header + 2 data
  EXPECT_EQ(q.pump(t, s, 0, 1), PumpResult::kMore);
  q.push_grid(grid(2), 0);
  EXPECT_EQ(q.counters().grid_frames_superseded, 2u);
  q.pump(t, s, 0);
  ASSERT_EQ(t.written.size(), 4u);
  EXPECT_EQ(t.written[1].id, SBP_ID_GRID_HEADER);
  EXPECT_EQ(t.written[1].data[SBP_GH_OFF_SEQ], 2);
  // The receiver drops grid 1 and completes grid 2: counters have no gap.
  sbd_config cfg;
  sbd_config_default(&cfg);
  sbd_decoder dec;
  sbd_init(&dec, &cfg);
  sbd_result last = SBD_ACCEPTED;
  for (const CanFrame& f : t.written) last = test::feed(dec, f, 0);
  EXPECT_EQ(last, SBD_GRID_COMPLETE);
  EXPECT_EQ(sbd_last_grid(&dec)->seq, 2);
}

TEST(TxQueue, StaleGridIsDroppedWhileTheBusIsFull) {
  TxQueue q(TxQueueOptions{8, 100'000});
  FakeTransport t;
  FrameSealer s;
  q.push_grid(grid(1), 0);
  q.push_command(command(true, 1), true, 0);
  t.script = {WriteResult::kOk, WriteResult::kNoBuffers};
  EXPECT_EQ(q.pump(t, s, 1000), PumpResult::kBackoff);  // the STOP went, the grid waits
  EXPECT_EQ(q.pump(t, s, 150'000), PumpResult::kIdle);   // too old now
  EXPECT_EQ(q.counters().grid_frames_stale, 3u);
  ASSERT_EQ(t.written.size(), 1u);
  EXPECT_EQ(t.written[0].id, SBP_ID_COMMAND);
}

TEST(TxQueue, LinkDownDropsTheGridKeepsTheStop) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  q.push_grid(grid(1), 0);
  q.push_command(command(true, 1), true, 0);
  t.script = {WriteResult::kLinkDown};
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kLinkDown);
  EXPECT_EQ(q.counters().grid_frames_link_down, 3u);
  EXPECT_EQ(q.pending_commands(), 1u);
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kIdle);  // link back: the STOP goes out
  ASSERT_EQ(t.written.size(), 1u);
  EXPECT_EQ(t.written[0].data[SBP_CMD_OFF_COMMAND], SBP_COMMAND_STOP);
}

TEST(TxQueue, UnsendableFrameIsDroppedNotRetriedForever) {
  TxQueue q;
  FakeTransport t;
  FrameSealer s;
  q.push_grid(grid(1), 0);
  t.script = {WriteResult::kFailed};
  EXPECT_EQ(q.pump(t, s, 0), PumpResult::kIdle);
  EXPECT_EQ(q.counters().frames_failed, 1u);
  EXPECT_EQ(t.written.size(), 2u);
}

}  // namespace
}  // namespace synet::can
