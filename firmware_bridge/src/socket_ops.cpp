// The real system calls behind SocketOps.
#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "synet_bridge/socketcan_transport.h"

namespace synet::can {
namespace {

int ifreq_for(const std::string& iface, ifreq& ifr) {
  if (iface.empty() || iface.size() >= IFNAMSIZ) return -ENODEV;
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, iface.data(), iface.size());
  return 0;
}

class SystemSocketOps final : public SocketOps {
 public:
  int open_raw() override {
    const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
    return fd < 0 ? -errno : fd;
  }
  int if_index(int fd, const std::string& iface) override {
    ifreq ifr;
    if (int e = ifreq_for(iface, ifr)) return e;
    if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return -errno;
    return ifr.ifr_ifindex;
  }
  int if_mtu(int fd, const std::string& iface) override {
    ifreq ifr;
    if (int e = ifreq_for(iface, ifr)) return e;
    if (::ioctl(fd, SIOCGIFMTU, &ifr) < 0) return -errno;
    return ifr.ifr_mtu;
  }
  int if_up(int fd, const std::string& iface) override {
    ifreq ifr;
    if (int e = ifreq_for(iface, ifr)) return e;
    if (::ioctl(fd, SIOCGIFFLAGS, &ifr) < 0) return -errno;
    return (ifr.ifr_flags & IFF_UP) ? 1 : 0;
  }
  int set_option(int fd, int level, int name, const void* value, unsigned len) override {
    return ::setsockopt(fd, level, name, value, len) < 0 ? -errno : 0;
  }
  int bind_can(int fd, int ifindex) override {
    sockaddr_can addr;
    std::memset(&addr, 0, sizeof addr);
    addr.can_family = AF_CAN;
    addr.can_ifindex = ifindex;
    return ::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0 ? -errno : 0;
  }
  long write(int fd, const void* buf, unsigned long len) override {
    const ssize_t n = ::write(fd, buf, len);
    return n < 0 ? -errno : n;
  }
  long read(int fd, void* buf, unsigned long len) override {
    const ssize_t n = ::read(fd, buf, len);
    return n < 0 ? -errno : n;
  }
  int poll_out(int fd, int timeout_ms) override {
    pollfd p{fd, POLLOUT, 0};
    const int r = ::poll(&p, 1, timeout_ms);
    return r < 0 ? -errno : r;
  }
  void close(int fd) override { ::close(fd); }
};

}  // namespace

std::shared_ptr<SocketOps> system_socket_ops() {
  static const std::shared_ptr<SocketOps> ops = std::make_shared<SystemSocketOps>();
  return ops;
}

}  // namespace synet::can
