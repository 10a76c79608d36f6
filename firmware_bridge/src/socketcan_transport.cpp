#include "synet_bridge/socketcan_transport.h"

#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include <cerrno>
#include <climits>
#include <cstring>

#include "sbp_protocol.h"

namespace synet::can {
namespace {

constexpr int64_t kLongAgo = INT64_MIN / 4;  // "never", safe to subtract from

std::string err_text(int neg_errno) { return std::strerror(-neg_errno); }

bool is_link_error(long e) { return e == -ENETDOWN || e == -ENXIO || e == -ENODEV; }

}  // namespace

SocketCanTransport::SocketCanTransport(SocketCanOptions opt, std::shared_ptr<SocketOps> ops)
    : opt_(std::move(opt)),
      ops_(std::move(ops)),
      last_problem_us_(kLongAgo),
      last_down_us_(kLongAgo),
      last_reopen_try_us_(kLongAgo) {}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) ops_->close(fd_);
}

Expected<std::unique_ptr<SocketCanTransport>> SocketCanTransport::open(SocketCanOptions opt,
                                                                       std::shared_ptr<SocketOps> ops) {
  std::unique_ptr<SocketCanTransport> t(new SocketCanTransport(std::move(opt), std::move(ops)));
  if (t->open_socket() < 0) return IoError("CAN interface '" + t->opt_.iface + "': " + t->what_);
  return t;
}

int SocketCanTransport::open_socket() {
  const int fd = ops_->open_raw();
  if (fd < 0) {
    what_ = "socket(PF_CAN, SOCK_RAW): " + err_text(fd) + " (kernel without CAN support?)";
    return fd;
  }
  auto fail = [&](int err, const char* where) {
    what_ = std::string(where) + ": " + err_text(err);
    ops_->close(fd);
    return err;
  };
  const int index = ops_->if_index(fd, opt_.iface);
  if (index < 0) return fail(index, "no such interface (SIOCGIFINDEX)");
  const int mtu = ops_->if_mtu(fd, opt_.iface);
  if (mtu < 0) return fail(mtu, "SIOCGIFMTU");
  bool fd_mode = opt_.allow_fd && mtu == static_cast<int>(CANFD_MTU);
  if (fd_mode) {
    const int on = 1;
    // A kernel without CAN FD refuses the option: stay classic.
    fd_mode = ops_->set_option(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
  }
  const can_err_mask_t mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK |
                              CAN_ERR_BUSOFF | CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (int e = ops_->set_option(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask); e < 0)
    return fail(e, "CAN_RAW_ERR_FILTER");
  // No data frames: this socket only sends, and reads error frames.
  if (int e = ops_->set_option(fd, SOL_CAN_RAW, CAN_RAW_FILTER, nullptr, 0); e < 0)
    return fail(e, "CAN_RAW_FILTER");
  if (int e = ops_->bind_can(fd, index); e < 0) return fail(e, "bind");
  fd_ = fd;
  fd_mode_ = fd_mode;
  bus_off_ = error_passive_ = false;
  return 0;
}

void SocketCanTransport::event(const std::string& what) {
  if (opt_.on_event) opt_.on_event(opt_.iface + ": " + what);
}

void SocketCanTransport::link_lost(int err, const char* where) {
  counters_.link_down++;
  last_down_us_ = monotonic_us();
  what_ = std::string(where) + ": " + err_text(err);
  ops_->close(fd_);
  fd_ = -1;
  event("link lost (" + what_ + "); reopening every " + std::to_string(opt_.reopen_interval_ms) + " ms");
}

WriteResult SocketCanTransport::write(const CanFrame& f) {
  if (fd_ < 0) return WriteResult::kLinkDown;
  long n;
  unsigned long size;
  if (f.fd) {
    if (!fd_mode_ || f.len > CANFD_MAX_DLEN) {
      counters_.write_errors++;
      what_ = "CAN FD frame on a classic CAN socket";
      return WriteResult::kFailed;
    }
    canfd_frame cf;
    std::memset(&cf, 0, sizeof cf);
    cf.can_id = f.id;
    cf.len = f.len;
    cf.flags = static_cast<uint8_t>(f.fd_flags & (CANFD_BRS | CANFD_ESI));
    std::memcpy(cf.data, f.data.data(), f.len);
    size = CANFD_MTU;
    n = ops_->write(fd_, &cf, size);
  } else {
    if (f.len > CAN_MAX_DLEN) {
      counters_.write_errors++;
      what_ = "classic frame longer than 8 bytes";
      return WriteResult::kFailed;
    }
    can_frame cf;
    std::memset(&cf, 0, sizeof cf);
    cf.can_id = f.id;
    cf.can_dlc = f.len;
    std::memcpy(cf.data, f.data.data(), f.len);
    size = CAN_MTU;
    n = ops_->write(fd_, &cf, size);
  }
  if (n == static_cast<long>(size)) {
    counters_.frames_written++;
    return WriteResult::kOk;
  }
  if (n == -EAGAIN || n == -EWOULDBLOCK) {
    counters_.would_block++;
    return WriteResult::kWouldBlock;
  }
  if (n == -ENOBUFS) {
    counters_.no_buffers++;
    return WriteResult::kNoBuffers;
  }
  if (is_link_error(n)) {
    link_lost(static_cast<int>(n), "write");
    return WriteResult::kLinkDown;
  }
  counters_.write_errors++;
  what_ = n < 0 ? "write: " + err_text(static_cast<int>(n)) : "short write";
  return WriteResult::kFailed;
}

void SocketCanTransport::wait_writable(int timeout_ms) {
  if (fd_ >= 0) ops_->poll_out(fd_, timeout_ms);
}

void SocketCanTransport::service(int64_t now_us) {
  if (fd_ < 0) {
    if (now_us - last_reopen_try_us_ < int64_t{opt_.reopen_interval_ms} * 1000) return;
    last_reopen_try_us_ = now_us;
    const int probe = ops_->open_raw();
    if (probe < 0) return;
    const int up = ops_->if_up(probe, opt_.iface);
    ops_->close(probe);
    if (up != 1) return;
    if (open_socket() == 0) {
      counters_.reopens++;
      event(std::string("link up: reopened (") + (fd_mode_ ? "CAN FD" : "classic CAN") + ")");
    }
    return;
  }
  // Drain error frames; a bounded loop so a babbling controller cannot stall us.
  for (int i = 0; i < 64; ++i) {
    canfd_frame cf;
    const long n = ops_->read(fd_, &cf, sizeof cf);
    if (n == -EAGAIN || n == -EWOULDBLOCK) return;
    if (n < 0) {
      // A raw socket reports ENETDOWN once when its interface goes down; the
      // socket itself survives a quick down/up, so only drop it if still down.
      if (is_link_error(n) && (n != -ENETDOWN || ops_->if_up(fd_, opt_.iface) != 1))
        link_lost(static_cast<int>(n), "read");
      return;
    }
    if (n >= static_cast<long>(CAN_MTU) && (cf.can_id & CAN_ERR_FLAG)) handle_error_frame(cf.can_id, cf.data, now_us);
  }
}

void SocketCanTransport::handle_error_frame(uint32_t can_id, const uint8_t* data, int64_t now_us) {
  counters_.error_frames++;
  const uint32_t cls = can_id & CAN_ERR_MASK;
  bool problem = (cls & (CAN_ERR_PROT | CAN_ERR_TRX | CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT | CAN_ERR_BUSERROR)) != 0;
  if (cls & CAN_ERR_BUSOFF) {
    if (!bus_off_) event("bus-off");
    bus_off_ = true;
    counters_.bus_off++;
  }
  if (cls & CAN_ERR_RESTARTED) {
    if (bus_off_) event("controller restarted after bus-off");
    bus_off_ = false;
    counters_.restarts++;
  }
  if (cls & CAN_ERR_CRTL) {
    const uint8_t c = data[1];
    if (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      if (!error_passive_) event("error-passive");
      error_passive_ = true;
      counters_.error_passive++;
    }
    if (c & CAN_ERR_CRTL_ACTIVE) {
      if (error_passive_) event("error-active again");
      error_passive_ = false;
    }
    if ((c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW | CAN_ERR_CRTL_RX_WARNING |
              CAN_ERR_CRTL_TX_WARNING)) != 0 || c == CAN_ERR_CRTL_UNSPEC)
      problem = true;
  }
  if (problem) {
    counters_.controller_problems++;
    last_problem_us_ = now_us;
  }
}

uint8_t SocketCanTransport::can_faults(int64_t now_us) const {
  const int64_t hold = int64_t{opt_.fault_hold_ms} * 1000;
  uint8_t bits = 0;
  if (bus_off_) bits |= SBP_CANFAULT_BUS_OFF;
  if (error_passive_) bits |= SBP_CANFAULT_ERROR_PASSIVE;
  if (now_us - last_problem_us_ < hold) bits |= SBP_CANFAULT_CONTROLLER;
  if (fd_ < 0 || now_us - last_down_us_ < hold) bits |= SBP_CANFAULT_TX_LOSS;
  return bits;
}

std::string SocketCanTransport::describe() const {
  if (fd_ < 0) return "socketcan:" + opt_.iface + " (link down: " + what_ + ")";
  return "socketcan:" + opt_.iface + (fd_mode_ ? " (CAN FD)" : " (classic CAN)");
}

}  // namespace synet::can
