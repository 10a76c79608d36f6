// open_transport(): "IFACE" or "log:FILE".
#include "synet_bridge/log_transport.h"
#if defined(__linux__)
#include "synet_bridge/socketcan_transport.h"
#endif

namespace synet::can {

Expected<std::unique_ptr<Transport>> open_transport(std::string_view spec, const TransportOptions& opt) {
  if (spec.starts_with("log:")) {
    auto t = LogTransport::open(std::string(spec.substr(4)), opt.log_iface, opt.log_fd);
    if (!t.ok()) return t.status();
    return std::unique_ptr<Transport>(std::move(t).value());
  }
  if (spec.empty()) return InvalidArgument("no CAN interface given (IFACE or log:FILE)");
#if !defined(__linux__)
  return Unsupported("CAN interface '" + std::string(spec) + "': SocketCAN needs Linux; use log:FILE");
#else
  SocketCanOptions so;
  so.iface = std::string(spec);
  so.allow_fd = opt.allow_fd;
  so.reopen_interval_ms = opt.reopen_interval_ms;
  so.fault_hold_ms = opt.fault_hold_ms;
  so.on_event = opt.on_event;
  auto t = SocketCanTransport::open(std::move(so));
  if (!t.ok()) return t.status();
  return std::unique_ptr<Transport>(std::move(t).value());
#endif
}

}  // namespace synet::can
