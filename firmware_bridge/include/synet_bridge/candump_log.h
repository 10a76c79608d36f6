// The candump log format (can-utils `candump -l` / `-L`, read by
// `canplayer`, python-can's CanutilsLogReader, Wireshark...):
//
//   (1700000000.123456) vcan0 123#DEADBEEF          classic, 11-bit ID
//   (1700000000.123456) vcan0 1F334455#0011         classic, 29-bit ID (8 hex digits)
//   (1700000000.123456) vcan0 123#R                 remote frame (optionally R<dlc>)
//   (1700000000.123456) vcan0 123##1DEADBEEF        CAN FD: '##', one hex digit of
//                                                   flags (1 = BRS, 2 = ESI, 4 = FDF), data
//   (1700000000.123456) vcan0 20000080#0000000000000000   error frame (CAN_ERR_FLAG set)
//
// Seconds are printed with at least 10 digits, microseconds with 6; data as
// upper-case hex pairs. The reader also accepts what other writers emit: '.'
// between data bytes, a fraction of any length, a trailing direction token
// (" R"/" T", python-can) and a classic "_<dlc>" suffix (newer can-utils).
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <string_view>

#include "synet/status.h"
#include "synet_bridge/can_frame.h"

namespace synet::can {

struct LoggedFrame {
  int64_t time_us = 0;  // timestamp, microseconds (since the epoch for candump)
  std::string iface;
  CanFrame frame;
};

// One line, without the newline.
std::string format_candump_line(const CanFrame& f, int64_t time_us, std::string_view iface);

// Parses one line (a trailing newline is fine). InvalidArgument says what is wrong.
Status parse_candump_line(std::string_view line, LoggedFrame& out);

class CandumpReader {
 public:
  static Expected<std::unique_ptr<CandumpReader>> open(const std::string& path);
  ~CandumpReader();
  // Reads the next frame: true, false at the end, or an error naming the line.
  Expected<bool> next(LoggedFrame& out);
  size_t line_number() const { return line_; }

 private:
  explicit CandumpReader(std::FILE* f, std::string path) : file_(f), path_(std::move(path)) {}
  std::FILE* file_;
  std::string path_;
  size_t line_ = 0;
};

}  // namespace synet::can
