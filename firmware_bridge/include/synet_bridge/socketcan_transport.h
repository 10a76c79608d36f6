// SocketCAN raw-socket transport (Linux).
//
//  - CAN FD when the interface's MTU is CANFD_MTU (72) and allowed;
//    classic frames are sent as classic frames either way.
//  - Non-blocking writes: EAGAIN -> kWouldBlock (poll for POLLOUT),
//    ENOBUFS (driver/qdisc queue full) -> kNoBuffers; the caller's TxQueue
//    decides what to retry and what to drop.
//  - Error frames (CAN_RAW_ERR_FILTER: bus-off, controller problems such as
//    error-passive or overflows, protocol/ack/transceiver errors, TX timeout,
//    restart) are read in service(), counted, and turned into SBP_CANFAULT_*
//    bits: bus-off until "restarted", error-passive until "back to error
//    active", the others for fault_hold_ms after the last one.
//  - A link that goes down (ENETDOWN) or away (ENXIO/ENODEV, e.g. the
//    interface was deleted and re-created) is closed; service() reopens it
//    every reopen_interval_ms once the interface is up again (MTU re-read).
//
// All system calls go through SocketOps so tests can inject errno values.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>

#include "synet_bridge/transport.h"

namespace synet::can {

// The system calls the transport makes. Each returns >= 0 on success and
// -errno on failure (never relies on the global errno).
class SocketOps {
 public:
  virtual ~SocketOps() = default;
  virtual int open_raw() = 0;  // socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW)
  virtual int if_index(int fd, const std::string& iface) = 0;
  virtual int if_mtu(int fd, const std::string& iface) = 0;
  virtual int if_up(int fd, const std::string& iface) = 0;  // 1 up, 0 down
  virtual int set_option(int fd, int level, int name, const void* value, unsigned len) = 0;
  virtual int bind_can(int fd, int ifindex) = 0;
  virtual long write(int fd, const void* buf, unsigned long len) = 0;
  virtual long read(int fd, void* buf, unsigned long len) = 0;  // non-blocking
  virtual int poll_out(int fd, int timeout_ms) = 0;
  virtual void close(int fd) = 0;
};
std::shared_ptr<SocketOps> system_socket_ops();

struct SocketCanOptions {
  std::string iface;
  bool allow_fd = true;
  int reopen_interval_ms = 100;
  int fault_hold_ms = 1000;
  // Called on state changes (link lost/reopened, bus-off, error-passive, ...)
  // from the thread that calls write()/service(); keep it cheap.
  std::function<void(const std::string&)> on_event;
};

class SocketCanTransport final : public Transport {
 public:
  // Opens and binds the socket; fails if the interface does not exist.
  static Expected<std::unique_ptr<SocketCanTransport>> open(SocketCanOptions opt,
                                                            std::shared_ptr<SocketOps> ops = system_socket_ops());
  ~SocketCanTransport() override;

  bool fd_capable() const override { return fd_mode_; }
  WriteResult write(const CanFrame& f) override;
  void wait_writable(int timeout_ms) override;
  void service(int64_t now_us) override;
  uint8_t can_faults(int64_t now_us) const override;
  TransportCounters counters() const override { return counters_; }
  std::string describe() const override;

  bool link_up() const { return fd_ >= 0; }

 private:
  SocketCanTransport(SocketCanOptions opt, std::shared_ptr<SocketOps> ops);
  // Opens, configures and binds a socket; returns 0 or -errno with what_ set.
  int open_socket();
  void link_lost(int err, const char* where);
  void handle_error_frame(uint32_t can_id, const uint8_t* data, int64_t now_us);
  void event(const std::string& what);

  SocketCanOptions opt_;
  std::shared_ptr<SocketOps> ops_;
  int fd_ = -1;
  bool fd_mode_ = false;
  bool bus_off_ = false, error_passive_ = false;
  int64_t last_problem_us_;  // last controller/protocol error frame
  int64_t last_down_us_;     // last time the link was lost
  int64_t last_reopen_try_us_;
  TransportCounters counters_;
  std::string what_;  // last failure, for messages
};

}  // namespace synet::can
