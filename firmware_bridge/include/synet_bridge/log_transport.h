// `log:FILE`: writes every frame as a candump log line (candump_log.h) for
// machines without CAN; `canplayer` or the controller sim replays it.
// Each line is flushed as it is written, so a killed process leaves a
// complete log. Never refuses a frame except on a write error.
#pragma once

#include <cstdio>
#include <memory>
#include <string>

#include "synet_bridge/transport.h"

namespace synet::can {

class LogTransport final : public Transport {
 public:
  // Creates (truncates) `path`. `fd`: the log stands for a CAN FD bus.
  static Expected<std::unique_ptr<LogTransport>> open(const std::string& path, std::string iface = "can0",
                                                      bool fd = false);
  ~LogTransport() override;

  bool fd_capable() const override { return fd_; }
  WriteResult write(const CanFrame& f) override;
  void wait_writable(int) override {}
  void service(int64_t) override {}
  uint8_t can_faults(int64_t) const override { return 0; }
  TransportCounters counters() const override { return counters_; }
  std::string describe() const override { return "log:" + path_ + (fd_ ? " (CAN FD)" : " (classic CAN)"); }

 private:
  LogTransport(std::FILE* f, std::string path, std::string iface, bool fd)
      : file_(f), path_(std::move(path)), iface_(std::move(iface)), fd_(fd) {}
  std::FILE* file_;
  std::string path_, iface_;
  bool fd_;
  TransportCounters counters_;
};

}  // namespace synet::can
