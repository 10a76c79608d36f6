// Encoder -> decoder round trips and the encoder's own checks.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "sbd_decoder.h"
#include "synet_bridge/messages.h"
#include "test_util.h"

namespace synet::can {
namespace {

using test::feed;

TEST(Encoder, CommandLayout) {
  StopState s;
  s.stop = true;
  s.reasons = SBP_STOP_OBSTACLE | SBP_STOP_SAFETY;
  s.source_frame = 0x1234;
  s.obstacle_m = 1.24f;
  CanFrame f = encode_command(s);
  EXPECT_EQ(f.id, SBP_ID_COMMAND);
  EXPECT_EQ(f.len, 8);
  EXPECT_FALSE(f.fd);
  EXPECT_EQ(f.data[0], 0);  // CRC and counter are the sealer's
  EXPECT_EQ(f.data[1], 0);
  EXPECT_EQ(f.data[2], SBP_COMMAND_STOP);
  EXPECT_EQ(f.data[3], SBP_STOP_OBSTACLE | SBP_STOP_SAFETY);
  EXPECT_EQ(f.data[4], 0x34);
  EXPECT_EQ(f.data[5], 0x12);
  EXPECT_EQ(f.data[6], 12);
  s.obstacle_m = -1;
  EXPECT_EQ(encode_command(s).data[6], SBP_OBSTACLE_NONE);
  s.obstacle_m = std::numeric_limits<float>::quiet_NaN();
  EXPECT_EQ(encode_command(s).data[6], SBP_OBSTACLE_NONE);
  s.obstacle_m = 30.f;  // beyond 25.4 m: "none/unknown" rather than a wrong number
  EXPECT_EQ(encode_command(s).data[6], SBP_OBSTACLE_NONE);
  s.obstacle_m = 25.4f;
  EXPECT_EQ(encode_command(s).data[6], 254);
}

TEST(Encoder, HeartbeatLayout) {
  HeartbeatState h;
  h.state = RuntimeState::kStalled;
  h.can_faults = SBP_CANFAULT_ERROR_PASSIVE | 0x0F;  // low nibble is not the CAN faults' place
  h.faults = SBP_FAULT_STALLED | SBP_FAULT_DEADLINE;
  h.frames = 0x1FF;
  h.latency_ms = 12.4f;
  h.deadline_misses = 300;
  h.model_id = 9;
  const CanFrame f = encode_heartbeat(h);
  EXPECT_EQ(f.id, SBP_ID_HEARTBEAT);
  EXPECT_EQ(f.data[2], SBP_STATE_STALLED | SBP_CANFAULT_ERROR_PASSIVE);
  EXPECT_EQ(f.data[3], SBP_FAULT_STALLED | SBP_FAULT_DEADLINE);
  EXPECT_EQ(f.data[4], 0xFF);
  EXPECT_EQ(f.data[5], 12);
  EXPECT_EQ(f.data[6], 300 % 256);
  EXPECT_EQ(f.data[7], 9);
  h.latency_ms = 1000;
  EXPECT_EQ(encode_heartbeat(h).data[5], 255);
  h.latency_ms = -1;
  EXPECT_EQ(encode_heartbeat(h).data[5], 255);
}

TEST(Encoder, WireCell) {
  EXPECT_EQ(wire_cell(0, true), 0);
  EXPECT_EQ(wire_cell(14, true), 14);
  EXPECT_EQ(wire_cell(15, true), 14);  // grid module's "free" -> the wire's top value
  EXPECT_EQ(wire_cell(3, false), SBP_CELL_INVALID);
}

TEST(Encoder, GridFrameCount) {
  EXPECT_EQ(grid_frame_count(16, 16, GridLayout::kClassic), 33u);
  EXPECT_EQ(grid_frame_count(24, 32, GridLayout::kClassic), 97u);
  EXPECT_EQ(grid_frame_count(24, 32, GridLayout::kFd), 8u);
  EXPECT_EQ(grid_frame_count(1, 1, GridLayout::kClassic), 2u);
  EXPECT_EQ(grid_frame_count(64, 32, GridLayout::kClassic), 257u);
  EXPECT_EQ(grid_frame_count(64, 33, GridLayout::kClassic), 0u);  // 265 data frames
  EXPECT_EQ(grid_frame_count(0, 5, GridLayout::kClassic), 0u);
}

TEST(Encoder, GridErrors) {
  std::vector<CanFrame> out(300);
  std::vector<uint8_t> cells(16, 1);
  GridMessage g{4, 4, GridKind::kImage, 0, cells};
  EXPECT_TRUE(encode_grid(g, GridLayout::kClassic, 0, out).ok());
  g.rows = 5;
  EXPECT_EQ(encode_grid(g, GridLayout::kClassic, 0, out).status().code(), StatusCode::kInvalidArgument);
  g.rows = 4;
  cells[3] = 16;
  auto r = encode_grid(g, GridLayout::kClassic, 0, out);
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("cell 3"), std::string::npos);
  cells[3] = 0;
  EXPECT_FALSE(encode_grid(g, GridLayout::kClassic, 0, std::span<CanFrame>(out.data(), 2)).ok());
  std::vector<uint8_t> many(64 * 40, 0);
  GridMessage big{64, 40, GridKind::kImage, 0, many};
  EXPECT_FALSE(encode_grid(big, GridLayout::kClassic, 0, out).ok());
  EXPECT_TRUE(encode_grid(big, GridLayout::kFd, 0, out).ok());
}

TEST(Encoder, FdFramesAndPadding) {
  std::vector<uint8_t> cells(130, 2);
  std::vector<CanFrame> out(3);
  auto n = encode_grid({10, 13, GridKind::kGround, 5, cells}, GridLayout::kFd, 9, out, true);
  ASSERT_TRUE(n.ok());
  ASSERT_EQ(*n, 3u);
  EXPECT_FALSE(out[0].fd);  // the header is a classic frame in both layouts
  EXPECT_EQ(out[0].data[SBP_GH_OFF_FORMAT], SBP_GRID_FORMAT(SBP_GRID_LAYOUT_FD, SBP_GRID_KIND_GROUND));
  EXPECT_TRUE(out[1].fd);
  EXPECT_EQ(out[1].len, 64);
  EXPECT_EQ(out[1].fd_flags, kFdBrs);
  EXPECT_EQ(out[2].id, SBP_ID_GRID_DATA_FD);
  // Frame 2 holds cells 120..129, then invalid padding.
  EXPECT_EQ(out[2].data[SBP_GD_OFF_CELLS + 4], 0x22);
  EXPECT_EQ(out[2].data[SBP_GD_OFF_CELLS + 5], 0xFF);
  EXPECT_EQ(out[2].data[63], 0xFF);
  auto no_brs = encode_grid({10, 13, GridKind::kGround, 5, cells}, GridLayout::kFd, 9, out, false);
  ASSERT_TRUE(no_brs.ok());
  EXPECT_EQ(out[1].fd_flags, 0);
}

TEST(Sealer, CountersPerIdentifier) {
  FrameSealer s;
  CanFrame hb = encode_heartbeat({});
  CanFrame cmd = encode_command({});
  EXPECT_EQ(s.next_counter(SBP_ID_HEARTBEAT), 0);
  s.seal(hb);
  EXPECT_EQ(hb.data[1], 0);
  s.advance(SBP_ID_HEARTBEAT);
  s.advance(SBP_ID_HEARTBEAT);
  s.seal(hb);
  EXPECT_EQ(hb.data[1], 2);
  EXPECT_EQ(hb.data[0], sbp_message_crc(SBP_ID_HEARTBEAT, hb.data.data(), hb.len));
  s.seal(cmd);
  EXPECT_EQ(cmd.data[1], 0);  // independent counter
  for (int i = 0; i < 256; ++i) s.advance(SBP_ID_COMMAND);
  EXPECT_EQ(s.next_counter(SBP_ID_COMMAND), 0);  // wraps
}

// Everything the encoder produces, sealed in order, passes the decoder and
// decodes to what was encoded.
TEST(RoundTrip, AllMessages) {
  sbd_config cfg;
  sbd_config_default(&cfg);
  sbd_decoder dec;
  ASSERT_EQ(sbd_init(&dec, &cfg), 0);
  FrameSealer sealer;
  uint32_t now = 0;
  auto send = [&](CanFrame f) {
    sealer.seal(f);
    sealer.advance(f.id);
    return feed(dec, f, now);
  };
  std::mt19937 rng(3);
  for (int round = 0; round < 300; ++round, now += 50) {
    StopState s;
    s.stop = rng() % 2;
    s.reasons = static_cast<uint8_t>(rng() & 0x7F);
    s.source_frame = static_cast<uint16_t>(rng());
    s.obstacle_m = static_cast<float>(rng() % 300) / 10.f;
    ASSERT_EQ(send(encode_command(s)), SBD_ACCEPTED);
    const sbd_command* c = sbd_last_command(&dec);
    EXPECT_EQ(c->command, s.stop ? SBP_COMMAND_STOP : SBP_COMMAND_GO);
    EXPECT_EQ(c->reasons, s.reasons);
    EXPECT_EQ(c->source_frame, s.source_frame);
    EXPECT_EQ(c->obstacle_dm, s.obstacle_m <= 25.4f ? static_cast<uint8_t>(std::lround(s.obstacle_m * 10)) : 255);

    HeartbeatState h;
    h.state = static_cast<RuntimeState>(rng() % 5);
    h.can_faults = static_cast<uint8_t>(rng() & 0xF0);
    h.faults = static_cast<uint8_t>(rng());
    h.frames = rng();
    h.latency_ms = static_cast<float>(rng() % 254);
    h.deadline_misses = rng();
    h.model_id = static_cast<uint8_t>(rng());
    ASSERT_EQ(send(encode_heartbeat(h)), SBD_ACCEPTED);
    const sbd_heartbeat* b = sbd_last_heartbeat(&dec);
    EXPECT_EQ(b->state, static_cast<uint8_t>(h.state));
    EXPECT_EQ(b->can_faults, h.can_faults);
    EXPECT_EQ(b->faults, h.faults);
    EXPECT_EQ(b->frame, h.frames & 0xFF);
    EXPECT_EQ(b->latency_ms, static_cast<uint8_t>(h.latency_ms));
    EXPECT_EQ(b->deadline_misses, h.deadline_misses & 0xFF);
    EXPECT_EQ(b->model_id, h.model_id);

    const int rows = 1 + static_cast<int>(rng() % 48), cols = 1 + static_cast<int>(rng() % 48);
    const GridLayout layout = rng() % 2 ? GridLayout::kFd : GridLayout::kClassic;
    if (grid_frame_count(static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), layout) == 0) continue;
    std::vector<uint8_t> cells(static_cast<size_t>(rows * cols));
    for (auto& v : cells) v = static_cast<uint8_t>(rng() % 16);
    std::vector<CanFrame> frames(grid_frame_count(static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), layout));
    const GridMessage g{static_cast<uint8_t>(rows), static_cast<uint8_t>(cols), GridKind::kImage,
                        static_cast<uint16_t>(round), cells};
    ASSERT_TRUE(encode_grid(g, layout, static_cast<uint8_t>(round), frames).ok());
    sbd_result last = SBD_ACCEPTED;
    for (const CanFrame& f : frames) last = send(f);
    ASSERT_EQ(last, SBD_GRID_COMPLETE) << rows << "x" << cols;
    const sbd_grid* got = sbd_last_grid(&dec);
    EXPECT_EQ(got->source_frame, round);
    EXPECT_EQ(got->layout, static_cast<uint8_t>(layout));
    for (int r = 0; r < rows; ++r)
      for (int k = 0; k < cols; ++k)
        ASSERT_EQ(sbd_grid_cell(got, static_cast<unsigned>(r), static_cast<unsigned>(k)), cells[static_cast<size_t>(r * cols + k)]);
  }
  for (int r = SBD_REJECT_UNKNOWN_ID; r < SBD_RESULT_COUNT; ++r) EXPECT_EQ(sbd_get_stats(&dec)->results[r], 0u) << r;
}

}  // namespace
}  // namespace synet::can
