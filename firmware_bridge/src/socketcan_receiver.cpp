#include "synet_bridge/socketcan_receiver.h"

#include <linux/can.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "synet_bridge/transport.h"

namespace synet::can {

Expected<std::unique_ptr<SocketCanReceiver>> SocketCanReceiver::open(const std::string& iface) {
  const std::string where = "CAN interface '" + iface + "': ";
  if (iface.empty() || iface.size() >= IFNAMSIZ) return InvalidArgument(where + "bad name");
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return IoError(where + "socket(PF_CAN): " + std::strerror(errno) + " (kernel without CAN support?)");
  auto fail = [&](const char* what) {
    const int e = errno;
    ::close(fd);
    return IoError(where + what + ": " + std::strerror(e));
  };
  ifreq ifr;
  std::memset(&ifr, 0, sizeof ifr);
  std::memcpy(ifr.ifr_name, iface.data(), iface.size());
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail("no such interface");
  const int index = ifr.ifr_ifindex;
  bool fd_mode = false;
  if (::ioctl(fd, SIOCGIFMTU, &ifr) == 0 && ifr.ifr_mtu == static_cast<int>(CANFD_MTU)) {
    const int on = 1;
    fd_mode = ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
  }
  const can_err_mask_t mask = CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0) return fail("CAN_RAW_ERR_FILTER");
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) return fail("SO_TIMESTAMP");
  // A deep receive queue: bursts of grid frames must not overflow it while
  // this process is descheduled. Best effort (FORCE needs CAP_NET_ADMIN; the
  // plain option is capped at net.core.rmem_max).
  const int rcvbuf = 4 << 20;
  if (::setsockopt(fd, SOL_SOCKET, SO_RCVBUFFORCE, &rcvbuf, sizeof rcvbuf) < 0)
    (void)::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &rcvbuf, sizeof rcvbuf);
  sockaddr_can addr;
  std::memset(&addr, 0, sizeof addr);
  addr.can_family = AF_CAN;
  addr.can_ifindex = index;
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) < 0) return fail("bind");
  return std::unique_ptr<SocketCanReceiver>(new SocketCanReceiver(fd, fd_mode));
}

SocketCanReceiver::~SocketCanReceiver() { ::close(fd_); }

Expected<bool> SocketCanReceiver::receive(CanFrame& out, int64_t& rx_realtime_us, int timeout_ms) {
  pollfd p{fd_, POLLIN, 0};
  const int pr = ::poll(&p, 1, timeout_ms);
  if (pr < 0) return errno == EINTR ? Expected<bool>(false) : IoError(std::string("poll: ") + std::strerror(errno));
  if (pr == 0) return false;

  canfd_frame cf;
  iovec iov{&cf, sizeof cf};
  alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval))];
  msghdr msg;
  std::memset(&msg, 0, sizeof msg);
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control;
  msg.msg_controllen = sizeof control;
  const ssize_t n = ::recvmsg(fd_, &msg, 0);
  if (n < 0) {
    if (errno == EAGAIN || errno == EINTR) return false;
    if (errno == ENETDOWN) {  // reported once; the socket works again when the link is back up
      link_down_ = true;
      return false;
    }
    return IoError(std::string("recvmsg: ") + std::strerror(errno));
  }
  if (n != static_cast<ssize_t>(CAN_MTU) && n != static_cast<ssize_t>(CANFD_MTU)) return false;
  link_down_ = false;
  out = CanFrame{};
  out.id = cf.can_id;
  out.fd = n == static_cast<ssize_t>(CANFD_MTU);
  out.len = static_cast<uint8_t>(cf.len > (out.fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN) ? 0 : cf.len);
  out.fd_flags = out.fd ? cf.flags : 0;
  std::memcpy(out.data.data(), cf.data, out.len);
  rx_realtime_us = realtime_us();
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMP) {
      timeval tv;
      std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
      rx_realtime_us = int64_t{tv.tv_sec} * 1000000 + tv.tv_usec;
    }
  }
  return true;
}

}  // namespace synet::can
