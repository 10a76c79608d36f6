// candump log lines: writing, reading, what other writers emit, and errors;
// the log: transport end to end.
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

#include "sbd_decoder.h"
#include "synet_bridge/candump_log.h"
#include "synet_bridge/log_transport.h"
#include "synet_bridge/transport.h"
#include "test_util.h"

namespace synet::can {
namespace {

CanFrame make(uint32_t id, std::initializer_list<uint8_t> data, bool fd = false, uint8_t flags = 0) {
  CanFrame f;
  f.id = id;
  f.fd = fd;
  f.fd_flags = flags;
  for (uint8_t b : data) f.data[f.len++] = b;
  return f;
}

LoggedFrame parse_ok(const std::string& line) {
  LoggedFrame out;
  const Status st = parse_candump_line(line, out);
  EXPECT_TRUE(st.ok()) << line << ": " << st.to_string();
  return out;
}

TEST(CandumpLog, FormatsLikeCandump) {
  const int64_t t = 1700000000123456;
  EXPECT_EQ(format_candump_line(make(0x123, {0xDE, 0xAD, 0xBE, 0xEF}), t, "vcan0"),
            "(1700000000.123456) vcan0 123#DEADBEEF");
  EXPECT_EQ(format_candump_line(make(0x5, {}), 42, "can0"), "(0000000000.000042) can0 005#");
  EXPECT_EQ(format_candump_line(make(0x1F334455 | kCanEffFlag, {0x00, 0x11}), t, "can1"),
            "(1700000000.123456) can1 1F334455#0011");
  EXPECT_EQ(format_candump_line(make(0x123, {0x01, 0x02}, true, kFdBrs), t, "vcan0"),
            "(1700000000.123456) vcan0 123##10102");
  CanFrame rtr = make(0x7FF, {});
  rtr.id |= kCanRtrFlag;
  rtr.len = 4;
  EXPECT_EQ(format_candump_line(rtr, t, "vcan0"), "(1700000000.123456) vcan0 7FF#R4");
  EXPECT_EQ(format_candump_line(make(kCanErrFlag | 0x40, {0, 0, 0, 0, 0, 0, 0, 0}), t, "vcan0"),
            "(1700000000.123456) vcan0 20000040#0000000000000000");
}

TEST(CandumpLog, ParsesWhatItWritesAndWhatOthersWrite) {
  LoggedFrame a = parse_ok("(1700000000.123456) vcan0 123#DEADBEEF\n");
  EXPECT_EQ(a.time_us, 1700000000123456);
  EXPECT_EQ(a.iface, "vcan0");
  EXPECT_EQ(a.frame, make(0x123, {0xDE, 0xAD, 0xBE, 0xEF}));
  // FD with FDF|BRS as 6.x kernels log it; dots between bytes; lower case.
  LoggedFrame b = parse_ok("(1.5) vcan0 456##5de.ad");
  EXPECT_EQ(b.time_us, 1500000);
  EXPECT_EQ(b.frame, make(0x456, {0xDE, 0xAD}, true, 0x5));
  // python-can writes a direction token.
  EXPECT_EQ(parse_ok("(0.000001) can0 001#8D00100100820100 R").frame.len, 8);
  EXPECT_EQ(parse_ok("(3.123456789) can0 001#00 T").time_us, 3123456);
  EXPECT_EQ(parse_ok("(1.0) can0 1F334455#0011").frame.id, 0x1F334455 | kCanEffFlag);
  EXPECT_EQ(parse_ok("(1.0) can0 20000040#0000000000000000").frame.id, kCanErrFlag | 0x40u);
  LoggedFrame r = parse_ok("(1.0) can0 123#R3");
  EXPECT_EQ(r.frame.id, 0x123 | kCanRtrFlag);
  EXPECT_EQ(r.frame.len, 3);
  EXPECT_EQ(parse_ok("(1.0) can0 123#1122334455667788_9").frame.len, 8);  // raw DLC 9 suffix
  std::string fd64 = "(1.0) can0 202##1";
  for (int i = 0; i < 64; ++i) fd64 += "AB";
  EXPECT_EQ(parse_ok(fd64).frame.len, 64);
}

TEST(CandumpLog, RejectsMalformedLines) {
  const char* bad[] = {
      "",
      "1700000000.1 vcan0 123#00",            // no parentheses
      "(1700000000) vcan0 123#00",            // no fraction
      "(17a.1) vcan0 123#00",                 // not a number
      "(1.1) vcan0",                          // no frame
      "(1.1) vcan0 12#00",                    // 2-digit id
      "(1.1) vcan0 800#00",                   // standard id > 0x7FF
      "(1.1) vcan0 123#0",                    // odd digits
      "(1.1) vcan0 123#zz",                   // not hex
      "(1.1) vcan0 123#001122334455667788",   // 9 bytes classic
      "(1.1) vcan0 123##1001122334455667788", // 9 bytes: not an FD length
      "(1.1) vcan0 123##",                    // FD without flags
      "(1.1) vcan0 123#00 X",                 // junk after the frame
      "(1.1) vcan0 123#00 R extra",
      "(1.1) vcan0 123#R9",
      "(1.1) vcan0 123",
  };
  for (const char* line : bad) {
    LoggedFrame out;
    const Status st = parse_candump_line(line, out);
    EXPECT_FALSE(st.ok()) << "accepted: " << line;
    EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  }
}

TEST(CandumpLog, FormatParseRoundTrip) {
  for (int len : {0, 1, 7, 8}) {
    CanFrame f = make(0x2A5, {});
    for (int i = 0; i < len; ++i) f.data[f.len++] = static_cast<uint8_t>(i * 31);
    const LoggedFrame back = parse_ok(format_candump_line(f, 123456789, "vcan1"));
    EXPECT_EQ(back.frame, f);
    EXPECT_EQ(back.time_us, 123456789);
  }
  for (int len : {0, 8, 12, 16, 20, 24, 32, 48, 64}) {
    CanFrame f = make(0x1ABCDE | kCanEffFlag, {}, true, kFdBrs | kFdEsi);
    for (int i = 0; i < len; ++i) f.data[f.len++] = static_cast<uint8_t>(255 - i);
    EXPECT_EQ(parse_ok(format_candump_line(f, 5, "vcan0")).frame, f);
  }
}

std::string temp_path(const char* name) {
  return (std::string(::testing::TempDir()) + "/") + name;
}

TEST(CandumpLog, ReaderNamesTheBadLine) {
  const std::string path = temp_path("synet_can_test_bad.log");
  {
    std::ofstream o(path);
    o << "(1.0) can0 123#00\n\n(2.0) can0 123#0\n";
  }
  auto r = CandumpReader::open(path);
  ASSERT_TRUE(r.ok());
  LoggedFrame f;
  auto first = (*r)->next(f);
  ASSERT_TRUE(first.ok());
  EXPECT_TRUE(*first);
  auto second = (*r)->next(f);
  ASSERT_FALSE(second.ok());
  EXPECT_NE(second.status().message().find("synet_can_test_bad.log:3"), std::string::npos) << second.status().to_string();
  EXPECT_FALSE(CandumpReader::open(temp_path("synet_can_test_missing.log")).ok());
}

TEST(LogTransport, WritesALogTheReaderAndDecoderAccept) {
  const std::string path = temp_path("synet_can_test_bridge.log");
  auto t = open_transport("log:" + path);
  ASSERT_TRUE(t.ok()) << t.status().to_string();
  EXPECT_FALSE((*t)->fd_capable());
  FrameSealer sealer;
  std::vector<CanFrame> frames(grid_frame_count(6, 6, GridLayout::kClassic));
  std::vector<uint8_t> cells(36, 9);
  ASSERT_TRUE(encode_grid({6, 6, GridKind::kImage, 1, cells}, GridLayout::kClassic, 0, frames).ok());
  HeartbeatState h;
  h.state = RuntimeState::kOk;
  frames.push_back(encode_heartbeat(h));
  for (CanFrame& f : frames) {
    sealer.seal(f);
    sealer.advance(f.id);
    ASSERT_EQ((*t)->write(f), WriteResult::kOk);
  }
  CanFrame fd;
  fd.fd = true;
  fd.len = 64;
  EXPECT_EQ((*t)->write(fd), WriteResult::kFailed);  // a classic log takes no FD frames
  EXPECT_EQ((*t)->counters().frames_written, frames.size());
  t->reset();

  auto r = CandumpReader::open(path);
  ASSERT_TRUE(r.ok());
  sbd_config cfg;
  sbd_config_default(&cfg);
  sbd_decoder dec;
  sbd_init(&dec, &cfg);
  LoggedFrame lf;
  size_t n = 0;
  int complete = 0;
  while (true) {
    auto more = (*r)->next(lf);
    ASSERT_TRUE(more.ok());
    if (!*more) break;
    EXPECT_EQ(lf.iface, "can0");
    EXPECT_GT(lf.time_us, int64_t{1600000000} * 1000000);
    complete += test::feed(dec, lf.frame, 0) == SBD_GRID_COMPLETE;
    ++n;
  }
  EXPECT_EQ(n, frames.size());
  EXPECT_EQ(complete, 1);
  EXPECT_EQ(sbd_last_heartbeat(&dec)->state, SBP_STATE_OK);

  EXPECT_FALSE(open_transport("log:").ok());
  EXPECT_FALSE(open_transport("log:/nonexistent-dir/x.log").ok());
  EXPECT_FALSE(open_transport("").ok());
}

}  // namespace
}  // namespace synet::can
