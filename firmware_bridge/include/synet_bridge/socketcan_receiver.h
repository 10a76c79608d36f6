// Receiving side of SocketCAN for host tools (the controller sim, replay):
// every frame on an interface, CAN FD when the MTU allows, error frames
// included, each with the kernel's receive timestamp (SO_TIMESTAMP).
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "synet/status.h"
#include "synet_bridge/can_frame.h"

namespace synet::can {

class SocketCanReceiver {
 public:
  static Expected<std::unique_ptr<SocketCanReceiver>> open(const std::string& iface);
  ~SocketCanReceiver();
  SocketCanReceiver(const SocketCanReceiver&) = delete;
  SocketCanReceiver& operator=(const SocketCanReceiver&) = delete;

  // Waits up to timeout_ms: true with a frame (and its kernel receive time,
  // CLOCK_REALTIME in us), false on timeout or while the interface is down.
  Expected<bool> receive(CanFrame& out, int64_t& rx_realtime_us, int timeout_ms);
  bool fd_mode() const { return fd_mode_; }
  // The interface reported "network down" since the last frame.
  bool link_down() const { return link_down_; }

 private:
  SocketCanReceiver(int fd, bool fd_mode) : fd_(fd), fd_mode_(fd_mode) {}
  int fd_;
  bool fd_mode_;
  bool link_down_ = false;
};

}  // namespace synet::can
