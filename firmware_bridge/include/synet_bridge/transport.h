// Where frames go: a CAN interface (SocketCAN) or a candump-format log file.
//
// A Transport only moves single frames and reports what happened; the
// policy (what to retry, what to drop, what goes first) lives in TxQueue and
// BridgeTx. All calls come from one thread (BridgeTx's transmit thread) or
// under BridgeTx's lock, so implementations need no locking of their own.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>

#include "synet/status.h"
#include "synet_bridge/can_frame.h"

namespace synet::can {

enum class WriteResult : uint8_t {
  kOk,          // accepted by the driver
  kWouldBlock,  // socket buffer full (EAGAIN): wait_writable(), then retry
  kNoBuffers,   // driver queue full (ENOBUFS): back off briefly, then retry
  kLinkDown,    // interface down or gone: service() reopens it
  kFailed,      // this frame cannot be sent (e.g. FD frame on a classic bus); drop it
};

struct TransportCounters {
  uint64_t frames_written = 0;
  uint64_t would_block = 0;  // EAGAIN results
  uint64_t no_buffers = 0;   // ENOBUFS results
  uint64_t link_down = 0;    // write/read errors that took the link down
  uint64_t write_errors = 0; // kFailed results
  uint64_t reopens = 0;      // successful reopen after the link was lost
  uint64_t error_frames = 0; // error frames received (CAN_ERR_FLAG)
  uint64_t bus_off = 0;
  uint64_t error_passive = 0;
  uint64_t controller_problems = 0;  // overflow / warning / protocol / ack / transceiver / tx timeout
  uint64_t restarts = 0;             // controller restarted after bus-off
};

class Transport {
 public:
  virtual ~Transport() = default;
  // Frames may be CAN FD (64 bytes) right now.
  virtual bool fd_capable() const = 0;
  // One non-blocking write.
  virtual WriteResult write(const CanFrame& f) = 0;
  // Waits up to timeout_ms until a write may succeed (poll POLLOUT); may return early.
  virtual void wait_writable(int timeout_ms) = 0;
  // Housekeeping, called regularly: reads error frames, reopens a lost link.
  virtual void service(int64_t now_us) = 0;
  // SBP_CANFAULT_* bits the transport knows of (bus-off, error-passive,
  // controller problems and link loss within the fault hold time).
  virtual uint8_t can_faults(int64_t now_us) const = 0;
  virtual TransportCounters counters() const = 0;
  virtual std::string describe() const = 0;
};

struct TransportOptions {
  bool allow_fd = true;              // SocketCAN: use CAN FD when the MTU is 72
  bool log_fd = false;               // log: the file stands for a CAN FD bus
  std::string log_iface = "can0";    // log: interface name written in each line
  int reopen_interval_ms = 100;      // SocketCAN: how often a lost link is retried
  int fault_hold_ms = 1000;          // how long an event-type fault bit stays set
  // SocketCAN: link/bus state changes, for the log (see SocketCanOptions::on_event).
  std::function<void(const std::string&)> on_event;
};

// "IFACE" (a SocketCAN interface such as can0 or vcan0) or "log:FILE".
Expected<std::unique_ptr<Transport>> open_transport(std::string_view spec, const TransportOptions& opt = {});

// CLOCK_MONOTONIC in microseconds.
int64_t monotonic_us();
// CLOCK_REALTIME in microseconds (for log timestamps).
int64_t realtime_us();

}  // namespace synet::can
