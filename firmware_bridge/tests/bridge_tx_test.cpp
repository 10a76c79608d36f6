// BridgeTx (encode + queue + transmit thread) and HeartbeatSender, against a
// fake transport. Timing assertions are loose: these run on a shared host.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>
#include <vector>

#include "sbd_decoder.h"
#include "synet_bridge/bridge_tx.h"
#include "synet_bridge/heartbeat_sender.h"
#include "test_util.h"

namespace synet::can {
namespace {

using namespace std::chrono_literals;
using test::FakeTransport;

struct Rig {
  FakeTransport* fake = nullptr;
  std::unique_ptr<BridgeTx> tx;
  explicit Rig(bool fd = true, BridgeOptions opt = {}) {
    auto t = std::make_unique<FakeTransport>();
    t->fd = fd;
    fake = t.get();
    auto r = BridgeTx::create(std::move(t), opt);
    EXPECT_TRUE(r.ok());
    tx = std::move(r).value();
  }
};

std::vector<uint8_t> cells(int n, uint8_t v = 5) { return std::vector<uint8_t>(static_cast<size_t>(n), v); }

TEST(BridgeTx, EverythingArrivesAndDecodes) {
  Rig rig(false);
  const auto c = cells(16 * 16);
  HeartbeatState h;
  h.state = RuntimeState::kOk;
  rig.tx->send_heartbeat(h);
  StopState go;
  go.stop = false;
  rig.tx->send_stop(go);
  ASSERT_TRUE(rig.tx->send_grid({16, 16, GridKind::kImage, 1, c}).ok());
  ASSERT_TRUE(rig.tx->flush(2s));
  const auto frames = rig.fake->frames();
  ASSERT_EQ(frames.size(), 35u);
  sbd_config cfg;
  sbd_config_default(&cfg);
  sbd_decoder dec;
  sbd_init(&dec, &cfg);
  int complete = 0;
  for (const CanFrame& f : frames) {
    const sbd_result r = test::feed(dec, f, 0);
    EXPECT_FALSE(SBD_IS_REJECT(r)) << sbd_result_name(r);
    complete += r == SBD_GRID_COMPLETE;
  }
  EXPECT_EQ(complete, 1);
  const BridgeStats s = rig.tx->stats();
  EXPECT_EQ(s.tx.sent, 35u);
  EXPECT_EQ(s.grids, 1u);
  EXPECT_EQ(s.pending, 0u);
}

TEST(BridgeTx, StopGoesFirstWhenTheBusIsBusy) {
  Rig rig(false);
  rig.fake->blocked = true;
  ASSERT_TRUE(rig.tx->send_grid({8, 8, GridKind::kImage, 1, cells(64)}).ok());
  rig.tx->send_heartbeat({});
  rig.tx->send_stop({});
  std::this_thread::sleep_for(20ms);
  rig.fake->blocked = false;
  ASSERT_TRUE(rig.tx->flush(2s));
  const auto frames = rig.fake->frames();
  ASSERT_EQ(frames.size(), 1u + 1u + 9u);
  EXPECT_EQ(frames[0].id, SBP_ID_COMMAND);
  EXPECT_EQ(frames[1].id, SBP_ID_HEARTBEAT);
  EXPECT_EQ(frames[2].id, SBP_ID_GRID_HEADER);
  EXPECT_GT(rig.tx->stats().tx.retries, 0u);
}

TEST(BridgeTx, GridLayoutFollowsTheTransport) {
  Rig fd(true), classic(false);
  EXPECT_EQ(fd.tx->grid_layout(), GridLayout::kFd);
  EXPECT_EQ(classic.tx->grid_layout(), GridLayout::kClassic);
  BridgeOptions o;
  o.grid_layout = GridLayout::kClassic;
  Rig forced(true, o);
  EXPECT_EQ(forced.tx->grid_layout(), GridLayout::kClassic);
  ASSERT_TRUE(fd.tx->send_grid({16, 16, GridKind::kImage, 1, cells(256)}).ok());
  ASSERT_TRUE(fd.tx->flush(2s));
  const auto frames = fd.fake->frames();
  ASSERT_EQ(frames.size(), 4u);  // header + 3 FD frames of 120 cells
  EXPECT_TRUE(frames[1].fd);
  EXPECT_EQ(frames[1].fd_flags, kFdBrs);
}

TEST(BridgeTx, BadGridIsRefused) {
  Rig rig;
  const Status st = rig.tx->send_grid({4, 4, GridKind::kImage, 1, cells(15)});
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(rig.tx->stats().grids, 0u);
}

TEST(BridgeTx, CanFaultsReachTheHeartbeat) {
  Rig rig;
  rig.fake->faults = SBP_CANFAULT_BUS_OFF;
  HeartbeatState h;
  h.can_faults = 0;
  const HeartbeatState sent = rig.tx->send_heartbeat(h);
  EXPECT_EQ(sent.can_faults, SBP_CANFAULT_BUS_OFF);
  ASSERT_TRUE(rig.tx->flush(2s));
  EXPECT_EQ(rig.fake->frames().back().data[SBP_HB_OFF_STATE] & SBP_CANFAULT_MASK, SBP_CANFAULT_BUS_OFF);
  // A superseded grid is load shedding, not a TX loss; a heartbeat that
  // never went out is one.
  rig.fake->faults = 0;
  rig.fake->blocked = true;
  ASSERT_TRUE(rig.tx->send_grid({4, 4, GridKind::kImage, 1, cells(16)}).ok());
  ASSERT_TRUE(rig.tx->send_grid({4, 4, GridKind::kImage, 2, cells(16)}).ok());
  EXPECT_FALSE(rig.tx->can_faults() & SBP_CANFAULT_TX_LOSS);
  rig.tx->send_heartbeat(h);
  rig.tx->send_heartbeat(h);
  EXPECT_TRUE(rig.tx->can_faults() & SBP_CANFAULT_TX_LOSS);
  rig.fake->blocked = false;
  EXPECT_TRUE(rig.tx->flush(2s));
  EXPECT_GT(rig.tx->stats().tx.grid_frames_superseded, 0u);
}

TEST(BridgeTx, InvalidOptions) {
  BridgeOptions o;
  o.grid_max_age_ms = 0;
  EXPECT_FALSE(BridgeTx::create(std::make_unique<FakeTransport>(), o).ok());
  EXPECT_FALSE(BridgeTx::create(nullptr).ok());
}

std::vector<CanFrame> heartbeats(const FakeTransport& t) {
  std::vector<CanFrame> out;
  for (const CanFrame& f : t.frames())
    if (f.id == SBP_ID_HEARTBEAT) out.push_back(f);
  return out;
}

TEST(HeartbeatSender, BeatsAtItsRateAndReportsAStalledProducer) {
  Rig rig;
  HeartbeatSender hb(*rig.tx, {10ms, 60ms, true});
  HeartbeatState s;
  s.state = RuntimeState::kOk;
  s.model_id = 3;
  hb.update(s);
  ASSERT_TRUE(hb.start().ok());
  EXPECT_FALSE(hb.start().ok());  // already running
  for (int i = 0; i < 20; ++i) {  // a producer refreshing every 10 ms
    std::this_thread::sleep_for(10ms);
    hb.update(s);
  }
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kOk);
  const uint64_t before = hb.beats();
  EXPECT_GE(before, 8u);  // ~20 expected; a loaded host may lose some
  // The producer stalls: the heartbeat goes on, saying so.
  std::this_thread::sleep_for(200ms);
  EXPECT_GE(hb.beats(), before + 8);
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kStalled);
  EXPECT_TRUE(hb.last_sent().faults & SBP_FAULT_STALLED);
  EXPECT_EQ(hb.last_sent().model_id, 3);
  // Fresh again.
  hb.update(s);
  std::this_thread::sleep_for(40ms);
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kOk);
  hb.stop();
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kShutdown);
  ASSERT_TRUE(rig.tx->flush(2s));
  const auto beats = heartbeats(*rig.fake);
  ASSERT_FALSE(beats.empty());
  EXPECT_EQ(beats.back().data[SBP_HB_OFF_STATE] & SBP_STATE_MASK, SBP_STATE_SHUTDOWN);
  // Consecutive counters: a decoder accepts the whole sequence.
  for (size_t i = 1; i < beats.size(); ++i)
    EXPECT_EQ(static_cast<uint8_t>(beats[i].data[1] - beats[i - 1].data[1]), 1) << i;
}

TEST(HeartbeatSender, AFaultStaysAFaultWhenStale) {
  Rig rig;
  HeartbeatSender hb(*rig.tx, {5ms, 10ms, false});
  HeartbeatState s;
  s.state = RuntimeState::kFault;
  hb.update(s);
  ASSERT_TRUE(hb.start().ok());
  std::this_thread::sleep_for(60ms);
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kFault);
  hb.stop();
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kFault);  // no shutdown beat configured
}

TEST(HeartbeatSender, NeverUpdatedStartsBootThenStalled) {
  Rig rig;
  HeartbeatSender hb(*rig.tx, {5ms, 30ms, false});
  ASSERT_TRUE(hb.start().ok());
  std::this_thread::sleep_for(5ms);
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kBoot);
  std::this_thread::sleep_for(80ms);
  EXPECT_EQ(hb.last_sent().state, RuntimeState::kStalled);
}

TEST(HeartbeatSender, RejectsAZeroPeriod) {
  Rig rig;
  HeartbeatSender hb(*rig.tx, {0ms, 30ms, false});
  EXPECT_EQ(hb.start().code(), StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace synet::can
