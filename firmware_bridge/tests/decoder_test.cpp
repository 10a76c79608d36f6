// The decoder's frame checks and its STOP state machine (sbd_decoder.h).
// Time unit in these tests: ms (the decoder's defaults are in ms).
#include <gtest/gtest.h>

#include "sbd_decoder.h"
#include "synet_bridge/messages.h"
#include "test_util.h"

namespace synet::can {
namespace {

using test::feed;
using test::sealed;

class DecoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    sbd_config_default(&cfg);
    ASSERT_EQ(sbd_init(&dec, &cfg), 0);
  }
  CanFrame hb_frame(RuntimeState s = RuntimeState::kOk) {
    HeartbeatState h;
    h.state = s;
    return sealed(encode_heartbeat(h), hb_ctr++);
  }
  sbd_result hb(uint32_t now, RuntimeState s = RuntimeState::kOk) { return feed(dec, hb_frame(s), now); }
  sbd_result cmd(uint32_t now, bool stop) {
    StopState s;
    s.stop = stop;
    s.reasons = stop ? SBP_STOP_OBSTACLE : 0;
    return feed(dec, sealed(encode_command(s), cmd_ctr++), now);
  }
  sbd_decision poll(uint32_t now) { return sbd_poll(&dec, now); }
  // Heartbeats every 50 from t0 until GO; returns the time of the last one.
  uint32_t reach_go(uint32_t t0) {
    EXPECT_EQ(cmd(t0, false), SBD_ACCEPTED);
    uint32_t t = t0;
    for (int i = 0; i < cfg.recover_heartbeats; ++i, t += 50) EXPECT_EQ(hb(t), SBD_ACCEPTED);
    t -= 50;
    const sbd_decision d = poll(t);
    EXPECT_FALSE(d.stop) << d.why;
    return t;
  }

  sbd_config cfg;
  sbd_decoder dec;
  uint8_t hb_ctr = 0, cmd_ctr = 0;
};

TEST_F(DecoderTest, StartsInStop) {
  const sbd_decision d = poll(0);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_NO_HEARTBEAT | SBD_WHY_NO_COMMAND);
  EXPECT_TRUE(d.changed);
  EXPECT_FALSE(poll(1).changed);
  EXPECT_EQ(sbd_last_heartbeat(&dec), nullptr);
  EXPECT_EQ(sbd_last_command(&dec), nullptr);
  EXPECT_EQ(sbd_last_grid(&dec), nullptr);
}

TEST_F(DecoderTest, GoNeedsRecoverHeartbeatsAndAGoCommand) {
  EXPECT_EQ(hb(0), SBD_ACCEPTED);
  EXPECT_EQ(poll(0).why, SBD_WHY_RECOVERING | SBD_WHY_NO_COMMAND);
  EXPECT_EQ(hb(50), SBD_ACCEPTED);
  EXPECT_EQ(hb(100), SBD_ACCEPTED);
  EXPECT_EQ(poll(100).why, SBD_WHY_NO_COMMAND);
  EXPECT_EQ(cmd(110, false), SBD_ACCEPTED);
  const sbd_decision d = poll(110);
  EXPECT_FALSE(d.stop);
  EXPECT_EQ(d.why, 0);
  EXPECT_EQ(d.since, 110u);
}

TEST_F(DecoderTest, HeartbeatTimeoutStopsAndNeedsRecovery) {
  const uint32_t t = reach_go(1000);
  cmd(t, false);
  EXPECT_FALSE(poll(t + 150).stop);  // not more than the timeout yet
  const sbd_decision d = poll(t + 151);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_HEARTBEAT_TIMEOUT);
  EXPECT_EQ(d.cause_time, t);  // evidence: the last valid heartbeat
  EXPECT_EQ(d.since - d.cause_time, 151u);
  EXPECT_EQ(sbd_get_stats(&dec)->stops, 1u);
  // Back: three good heartbeats before GO.
  hb(t + 200);
  EXPECT_EQ(poll(t + 200).why, SBD_WHY_RECOVERING);
  hb(t + 250);
  EXPECT_TRUE(poll(t + 250).stop);
  cmd(t + 260, false);
  hb(t + 300);
  EXPECT_FALSE(poll(t + 300).stop);
}

TEST_F(DecoderTest, AGapNoPollSawStillCounts) {
  const uint32_t t = reach_go(0);
  cmd(t + 100, false);
  hb(t + 200);  // 200 > 150 since the previous one, but nobody polled in between
  const sbd_decision d = poll(t + 200);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_RECOVERING);
  EXPECT_EQ(d.cause_time, t);
}

TEST_F(DecoderTest, BadCrcHeartbeatStopsUntilRecovered) {
  const uint32_t t = reach_go(0);
  CanFrame f = hb_frame();
  f.data[SBP_HB_OFF_FRAME] ^= 0x01;  // corrupted after sealing
  EXPECT_EQ(feed(dec, f, t + 10), SBD_REJECT_CRC);
  sbd_decision d = poll(t + 10);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_HEARTBEAT_INVALID);
  EXPECT_EQ(d.since - d.cause_time, 0u);
  cmd(t + 20, false);
  hb(t + 50);
  hb(t + 100);
  EXPECT_TRUE(poll(t + 100).stop);
  hb(t + 150);
  d = poll(t + 150);
  EXPECT_FALSE(d.stop) << d.why;
}

TEST_F(DecoderTest, RepeatedAndStaleCountersAreRejected) {
  const uint32_t t = reach_go(0);
  const CanFrame f = hb_frame();
  EXPECT_EQ(feed(dec, f, t + 50), SBD_ACCEPTED);
  EXPECT_EQ(feed(dec, f, t + 60), SBD_REJECT_COUNTER_REPEAT);  // replayed
  EXPECT_EQ(poll(t + 60).why & SBD_WHY_HEARTBEAT_INVALID, SBD_WHY_HEARTBEAT_INVALID);
  // An old frame (counter far behind) is stale.
  HeartbeatState h;
  h.state = RuntimeState::kOk;
  EXPECT_EQ(feed(dec, sealed(encode_heartbeat(h), static_cast<uint8_t>(hb_ctr - 10)), t + 70),
            SBD_REJECT_COUNTER_STALE);
  EXPECT_EQ(sbd_get_stats(&dec)->results[SBD_REJECT_COUNTER_REPEAT], 1u);
  EXPECT_EQ(sbd_get_stats(&dec)->results[SBD_REJECT_COUNTER_STALE], 1u);
}

TEST_F(DecoderTest, CounterWindowToleratesLostFrames) {
  EXPECT_EQ(hb(0), SBD_ACCEPTED);  // counter 0 syncs
  hb_ctr = 2;                      // one lost
  EXPECT_EQ(hb(50), SBD_ACCEPTED);
  hb_ctr = 5;  // two lost: delta 3 = max_counter_delta
  EXPECT_EQ(hb(100), SBD_ACCEPTED);
  hb_ctr = 9;  // delta 4: too many lost
  EXPECT_EQ(hb(150), SBD_REJECT_COUNTER_STALE);
  EXPECT_EQ(hb(200), SBD_ACCEPTED);  // follows on from the adopted value
}

TEST_F(DecoderTest, CounterWrapsModulo256) {
  hb_ctr = 254;
  for (int i = 0; i < 5; ++i) EXPECT_EQ(hb(static_cast<uint32_t>(i * 50)), SBD_ACCEPTED) << i;
}

TEST_F(DecoderTest, RestartedSenderIsFollowedAfterOneRejection) {
  const uint32_t t = reach_go(0);
  hb_ctr = 100;
  EXPECT_EQ(hb(t + 50), SBD_REJECT_COUNTER_STALE);
  EXPECT_TRUE(poll(t + 50).stop);
  cmd(t + 60, false);
  for (uint32_t k = 1; k <= 3; ++k) EXPECT_EQ(hb(t + 50 + 50 * k), SBD_ACCEPTED);
  EXPECT_FALSE(poll(t + 200).stop);
}

TEST_F(DecoderTest, WrongLengthAndUnknownIds) {
  const uint32_t t = reach_go(0);
  cmd(t, false);
  CanFrame f = hb_frame();
  f.len = 7;
  EXPECT_EQ(feed(dec, f, t + 1), SBD_REJECT_LENGTH);
  EXPECT_EQ(poll(t + 1).why, SBD_WHY_HEARTBEAT_INVALID);
  EXPECT_EQ(sbd_on_frame(&dec, SBP_ID_HEARTBEAT, nullptr, 8, t + 1), SBD_REJECT_LENGTH);

  sbd_decoder d2;
  ASSERT_EQ(sbd_init(&d2, &cfg), 0);
  const uint8_t data[8] = {};
  EXPECT_EQ(sbd_on_frame(&d2, 0x123, data, 8, 0), SBD_REJECT_UNKNOWN_ID);
  EXPECT_EQ(sbd_on_frame(&d2, SBP_ID_HEARTBEAT | kCanEffFlag, data, 8, 0), SBD_REJECT_UNKNOWN_ID);
  EXPECT_EQ(sbd_on_frame(&d2, SBP_ID_COMMAND | kCanRtrFlag, data, 0, 0), SBD_REJECT_UNKNOWN_ID);
  EXPECT_EQ(sbd_on_frame(&d2, SBP_ID_COMMAND | kCanErrFlag, data, 8, 0), SBD_REJECT_UNKNOWN_ID);
  EXPECT_EQ(sbd_get_stats(&d2)->results[SBD_REJECT_UNKNOWN_ID], 4u);
  EXPECT_EQ(sbd_get_stats(&d2)->frames, 4u);
}

TEST_F(DecoderTest, UnknownIdsAndGridRejectsLeaveTheDecisionAlone) {
  const uint32_t t = reach_go(0);
  const uint8_t data[8] = {};
  EXPECT_EQ(sbd_on_frame(&dec, 0x7FF, data, 8, t + 1), SBD_REJECT_UNKNOWN_ID);
  EXPECT_EQ(sbd_on_frame(&dec, SBP_ID_GRID_DATA, data, 7, t + 1), SBD_REJECT_LENGTH);
  EXPECT_EQ(sbd_on_frame(&dec, SBP_ID_GRID_HEADER, data, 8, t + 1), SBD_REJECT_CRC);
  EXPECT_FALSE(poll(t + 1).stop);
}

TEST_F(DecoderTest, RuntimeStatesOtherThanOkStop) {
  for (RuntimeState s : {RuntimeState::kFault, RuntimeState::kStalled, RuntimeState::kShutdown, RuntimeState::kBoot}) {
    sbd_init(&dec, &cfg);
    hb_ctr = cmd_ctr = 0;
    const uint32_t t = reach_go(0);
    EXPECT_EQ(hb(t + 50, s), SBD_ACCEPTED);
    const sbd_decision d = poll(t + 50);
    EXPECT_TRUE(d.stop);
    EXPECT_EQ(d.why, SBD_WHY_RUNTIME_STATE);
    EXPECT_EQ(d.cause_time, t + 50);
    EXPECT_EQ(sbd_last_heartbeat(&dec)->state, static_cast<uint8_t>(s));
    cmd(t + 60, false);
    hb(t + 100);
    EXPECT_EQ(poll(t + 100).why, SBD_WHY_RECOVERING);
    hb(t + 150);
    hb(t + 200);
    EXPECT_FALSE(poll(t + 200).stop);
  }
}

TEST_F(DecoderTest, HeartbeatStateOutOfRangeIsRejected) {
  const uint32_t t = reach_go(0);
  CanFrame f = encode_heartbeat({});
  f.data[SBP_HB_OFF_STATE] = 0x09;
  EXPECT_EQ(feed(dec, sealed(f, hb_ctr++), t + 50), SBD_REJECT_FIELD);
  EXPECT_EQ(poll(t + 50).why, SBD_WHY_HEARTBEAT_INVALID);
}

TEST_F(DecoderTest, HeartbeatFieldsAreDecoded) {
  HeartbeatState h;
  h.state = RuntimeState::kFault;
  h.can_faults = SBP_CANFAULT_BUS_OFF | SBP_CANFAULT_TX_LOSS;
  h.faults = SBP_FAULT_INTERNAL;
  h.frames = 43;
  h.latency_ms = -1;
  h.deadline_misses = 259;
  h.model_id = 7;
  EXPECT_EQ(feed(dec, sealed(encode_heartbeat(h), 6), 0), SBD_ACCEPTED);
  const sbd_heartbeat* got = sbd_last_heartbeat(&dec);
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(got->state, SBP_STATE_FAULT);
  EXPECT_EQ(got->can_faults, SBP_CANFAULT_BUS_OFF | SBP_CANFAULT_TX_LOSS);
  EXPECT_EQ(got->faults, SBP_FAULT_INTERNAL);
  EXPECT_EQ(got->frame, 43);
  EXPECT_EQ(got->latency_ms, 255);
  EXPECT_EQ(got->deadline_misses, 3);
  EXPECT_EQ(got->model_id, 7);
}

TEST_F(DecoderTest, CommandStopAndGo) {
  const uint32_t t = reach_go(0);
  EXPECT_EQ(cmd(t + 5, true), SBD_ACCEPTED);
  sbd_decision d = poll(t + 6);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_COMMAND_STOP);
  EXPECT_EQ(d.cause_time, t + 5);
  EXPECT_EQ(d.since, t + 6);
  EXPECT_EQ(sbd_last_command(&dec)->reasons, SBP_STOP_OBSTACLE);
  cmd(t + 30, true);  // still STOP: the cause stays the first STOP frame
  EXPECT_EQ(poll(t + 30).cause_time, t + 5);
  cmd(t + 40, false);
  d = poll(t + 40);
  EXPECT_FALSE(d.stop);
  EXPECT_TRUE(d.changed);
}

TEST_F(DecoderTest, CorruptedCommandIsPresumedStop) {
  const uint32_t t = reach_go(0);
  StopState s;
  s.stop = false;
  CanFrame f = sealed(encode_command(s), cmd_ctr++);
  f.data[SBP_CMD_OFF_COMMAND] = SBP_COMMAND_STOP;  // a bit flipped on the wire
  EXPECT_EQ(feed(dec, f, t + 5), SBD_REJECT_CRC);
  EXPECT_EQ(poll(t + 5).why, SBD_WHY_COMMAND_INVALID);
  EXPECT_EQ(cmd(t + 10, false), SBD_ACCEPTED);
  EXPECT_FALSE(poll(t + 10).stop);

  CanFrame g = encode_command(s);
  g.data[SBP_CMD_OFF_COMMAND] = 7;  // valid CRC, undefined command
  EXPECT_EQ(feed(dec, sealed(g, cmd_ctr++), t + 20), SBD_REJECT_FIELD);
  EXPECT_EQ(poll(t + 20).why, SBD_WHY_COMMAND_INVALID);
  CanFrame shortf = encode_command(s);
  shortf.len = 2;
  sbd_init(&dec, &cfg);
  EXPECT_EQ(feed(dec, shortf, 0), SBD_REJECT_LENGTH);
  EXPECT_EQ(poll(0).why, SBD_WHY_NO_HEARTBEAT | SBD_WHY_NO_COMMAND | SBD_WHY_COMMAND_INVALID);
}

TEST_F(DecoderTest, CommandTimeout) {
  uint32_t t = reach_go(0);
  const uint32_t last_cmd = 0;  // reach_go sent the GO command at 0
  for (uint32_t k = 1; k <= 6; ++k) hb(t + 50 * k);
  t += 300;
  const sbd_decision d = poll(t);  // 400 since the command > 300
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why, SBD_WHY_COMMAND_TIMEOUT);
  EXPECT_EQ(d.cause_time, last_cmd);

  cfg.command_timeout = 0;  // not monitored
  sbd_init(&dec, &cfg);
  hb_ctr = cmd_ctr = 0;
  t = reach_go(0);
  for (uint32_t k = 1; k <= 20; ++k) hb(t + 50 * k);
  EXPECT_FALSE(poll(t + 1000).stop);
}

TEST_F(DecoderTest, ClockWrapsAround) {
  const uint32_t t0 = 0xFFFFFF00u;
  uint32_t t = reach_go(t0);
  for (int k = 0; k < 10; ++k) {
    t += 50;
    hb(t);
    cmd(t, false);
    ASSERT_FALSE(poll(t).stop) << k;
  }
  EXPECT_LT(t, t0);  // wrapped
  EXPECT_TRUE(poll(t + 151).stop);
}

TEST_F(DecoderTest, TimeoutIsLatchedBeyondHalfTheClockRange) {
  const uint32_t t = reach_go(0);
  EXPECT_TRUE(poll(t + 151).stop);
  // 2^32 - 10 later, a plain difference would look like -10: still timed out.
  const sbd_decision d = poll(t + 0xFFFFFFF6u);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.why & SBD_WHY_HEARTBEAT_TIMEOUT, SBD_WHY_HEARTBEAT_TIMEOUT);
}

TEST_F(DecoderTest, CombinedStopTakesTheOldestEvidence) {
  const uint32_t t = reach_go(0);
  cmd(t + 100, true);  // a STOP command (it would be the newer cause)
  const sbd_decision d = poll(t + 200);  // and the heartbeat timed out (older evidence: t)
  EXPECT_EQ(d.why, SBD_WHY_HEARTBEAT_TIMEOUT | SBD_WHY_COMMAND_STOP);
  EXPECT_EQ(d.cause_time, t);
}

TEST(DecoderConfig, OutOfRangeIsRefusedAndFailsSafe) {
  sbd_config cfg;
  sbd_config_default(&cfg);
  sbd_decoder dec;
  cfg.heartbeat_timeout = 0;
  EXPECT_EQ(sbd_init(&dec, &cfg), -1);
  EXPECT_TRUE(sbd_poll(&dec, 0).stop);
  HeartbeatState h;
  h.state = RuntimeState::kOk;
  EXPECT_EQ(test::feed(dec, sealed(encode_heartbeat(h), 0), 0), SBD_REJECT_UNKNOWN_ID);
  sbd_config_default(&cfg);
  cfg.max_counter_delta = 0;
  EXPECT_EQ(sbd_init(&dec, &cfg), -1);
  cfg.max_counter_delta = 128;
  EXPECT_EQ(sbd_init(&dec, &cfg), -1);
  sbd_config_default(&cfg);
  cfg.recover_heartbeats = 0;
  EXPECT_EQ(sbd_init(&dec, &cfg), -1);
  EXPECT_EQ(sbd_init(&dec, nullptr), -1);
  sbd_config_default(&cfg);
  EXPECT_EQ(sbd_init(&dec, &cfg), 0);
}

TEST(DecoderNames, AreDefined) {
  for (int r = 0; r < SBD_RESULT_COUNT; ++r) EXPECT_STRNE(sbd_result_name(static_cast<sbd_result>(r)), "?");
  for (unsigned b = 0; b < SBD_WHY_COUNT; ++b) EXPECT_STRNE(sbd_why_name(static_cast<uint16_t>(1u << b)), "?");
  EXPECT_STREQ(sbd_why_name(0x8000), "?");
}

}  // namespace
}  // namespace synet::can
