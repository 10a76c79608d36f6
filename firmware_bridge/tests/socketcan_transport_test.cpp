// SocketCanTransport against scripted system calls: socket setup, errno
// mapping, link loss and reopening, error frames -> fault bits.
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>

#include <gtest/gtest.h>

#include <cerrno>
#include <cstring>
#include <deque>
#include <set>
#include <string>
#include <vector>

#include "sbp_protocol.h"
#include "synet_bridge/socketcan_transport.h"

namespace synet::can {
namespace {

struct Option {
  int fd, level, name;
  std::vector<uint8_t> value;
};

class FakeOps final : public SocketOps {
 public:
  bool can_supported = true, exists = true, up = true, fd_option_ok = true;
  int mtu = static_cast<int>(CANFD_MTU);
  int next_fd = 10;
  std::set<int> open_fds;
  std::vector<Option> options;
  std::vector<std::pair<int, int>> binds;  // fd, ifindex
  std::deque<long> write_results;          // scripted; empty: success
  std::vector<std::vector<uint8_t>> writes;
  std::deque<long> read_results;                 // scripted errors (negative) before frames
  std::deque<std::vector<uint8_t>> read_frames;  // then these; then -EAGAIN

  int open_raw() override {
    if (!can_supported) return -EAFNOSUPPORT;
    open_fds.insert(next_fd);
    return next_fd++;
  }
  int if_index(int, const std::string&) override { return exists ? 3 : -ENODEV; }
  int if_mtu(int, const std::string&) override { return exists ? mtu : -ENODEV; }
  int if_up(int, const std::string&) override { return exists ? (up ? 1 : 0) : -ENODEV; }
  int set_option(int fd, int level, int name, const void* value, unsigned len) override {
    if (level == SOL_CAN_RAW && name == CAN_RAW_FD_FRAMES && !fd_option_ok) return -ENOPROTOOPT;
    const auto* p = static_cast<const uint8_t*>(value);
    options.push_back({fd, level, name, std::vector<uint8_t>(p, p + (value ? len : 0))});
    return 0;
  }
  int bind_can(int fd, int ifindex) override {
    binds.emplace_back(fd, ifindex);
    return 0;
  }
  long write(int, const void* buf, unsigned long len) override {
    const auto* p = static_cast<const uint8_t*>(buf);
    writes.emplace_back(p, p + len);
    if (write_results.empty()) return static_cast<long>(len);
    const long r = write_results.front();
    write_results.pop_front();
    return r;
  }
  long read(int, void* buf, unsigned long len) override {
    if (!read_results.empty()) {
      const long r = read_results.front();
      read_results.pop_front();
      return r;
    }
    if (read_frames.empty()) return -EAGAIN;
    const std::vector<uint8_t> f = read_frames.front();
    read_frames.pop_front();
    std::memcpy(buf, f.data(), std::min<size_t>(len, f.size()));
    return static_cast<long>(f.size());
  }
  int poll_out(int, int) override { return 1; }
  void close(int fd) override { open_fds.erase(fd); }

  const Option* option(int name) const {
    for (const Option& o : options)
      if (o.level == SOL_CAN_RAW && o.name == name) return &o;
    return nullptr;
  }
  void error_frame(uint32_t cls, uint8_t d1 = 0) {
    can_frame cf;
    std::memset(&cf, 0, sizeof cf);
    cf.can_id = CAN_ERR_FLAG | cls;
    cf.can_dlc = CAN_ERR_DLC;
    cf.data[1] = d1;
    const auto* p = reinterpret_cast<const uint8_t*>(&cf);
    read_frames.emplace_back(p, p + sizeof cf);
  }
};

struct Fixture {
  std::shared_ptr<FakeOps> ops = std::make_shared<FakeOps>();
  std::vector<std::string> events;
  std::unique_ptr<SocketCanTransport> t;
  bool open(bool allow_fd = true) {
    SocketCanOptions o;
    o.iface = "vcan0";
    o.allow_fd = allow_fd;
    o.reopen_interval_ms = 100;
    o.fault_hold_ms = 1000;
    o.on_event = [this](const std::string& e) { events.push_back(e); };
    auto r = SocketCanTransport::open(o, ops);
    if (!r.ok()) return false;
    t = std::move(r).value();
    return true;
  }
};

CanFrame classic(uint32_t id, std::initializer_list<uint8_t> data) {
  CanFrame f;
  f.id = id;
  for (uint8_t b : data) f.data[f.len++] = b;
  return f;
}

TEST(SocketCan, OpensCanFdWhenTheMtuAllows) {
  Fixture x;
  ASSERT_TRUE(x.open());
  EXPECT_TRUE(x.t->fd_capable());
  EXPECT_TRUE(x.t->link_up());
  ASSERT_NE(x.ops->option(CAN_RAW_FD_FRAMES), nullptr);
  const Option* err = x.ops->option(CAN_RAW_ERR_FILTER);
  ASSERT_NE(err, nullptr);
  can_err_mask_t mask;
  std::memcpy(&mask, err->value.data(), sizeof mask);
  for (uint32_t bit : {CAN_ERR_BUSOFF, CAN_ERR_CRTL, CAN_ERR_PROT, CAN_ERR_RESTARTED, CAN_ERR_TX_TIMEOUT, CAN_ERR_ACK})
    EXPECT_TRUE(mask & bit) << bit;
  const Option* filter = x.ops->option(CAN_RAW_FILTER);
  ASSERT_NE(filter, nullptr);
  EXPECT_TRUE(filter->value.empty());  // no data frames on the sending socket
  ASSERT_EQ(x.ops->binds.size(), 1u);
  EXPECT_EQ(x.ops->binds[0].second, 3);
  EXPECT_NE(x.t->describe().find("CAN FD"), std::string::npos);
}

TEST(SocketCan, ClassicWhenMtu16OrFdRefusedOrNotAllowed) {
  Fixture a;
  a.ops->mtu = static_cast<int>(CAN_MTU);
  ASSERT_TRUE(a.open());
  EXPECT_FALSE(a.t->fd_capable());
  EXPECT_EQ(a.ops->option(CAN_RAW_FD_FRAMES), nullptr);
  Fixture b;
  b.ops->fd_option_ok = false;
  ASSERT_TRUE(b.open());
  EXPECT_FALSE(b.t->fd_capable());
  Fixture c;
  ASSERT_TRUE(c.open(false));
  EXPECT_FALSE(c.t->fd_capable());
}

TEST(SocketCan, OpenErrorsSayWhatIsWrong) {
  Fixture a;
  a.ops->exists = false;
  SocketCanOptions o;
  o.iface = "can9";
  auto r = SocketCanTransport::open(o, a.ops);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("can9"), std::string::npos);
  EXPECT_NE(r.status().message().find("no such interface"), std::string::npos);
  EXPECT_TRUE(a.ops->open_fds.empty());  // the socket was closed again
  Fixture b;
  b.ops->can_supported = false;
  auto r2 = SocketCanTransport::open(o, b.ops);
  ASSERT_FALSE(r2.ok());
  EXPECT_NE(r2.status().message().find("kernel without CAN"), std::string::npos);
}

TEST(SocketCan, WritesClassicAndFdFrames) {
  Fixture x;
  ASSERT_TRUE(x.open());
  EXPECT_EQ(x.t->write(classic(0x123, {0xDE, 0xAD})), WriteResult::kOk);
  ASSERT_EQ(x.ops->writes.back().size(), CAN_MTU);
  can_frame cf;
  std::memcpy(&cf, x.ops->writes.back().data(), sizeof cf);
  EXPECT_EQ(cf.can_id, 0x123u);
  EXPECT_EQ(cf.can_dlc, 2);
  EXPECT_EQ(cf.data[1], 0xAD);
  CanFrame fd;
  fd.id = 0x202;
  fd.fd = true;
  fd.fd_flags = kFdBrs | kFdFdf;
  fd.len = 64;
  fd.data[63] = 0x5A;
  EXPECT_EQ(x.t->write(fd), WriteResult::kOk);
  ASSERT_EQ(x.ops->writes.back().size(), CANFD_MTU);
  canfd_frame ff;
  std::memcpy(&ff, x.ops->writes.back().data(), sizeof ff);
  EXPECT_EQ(ff.len, 64);
  EXPECT_EQ(ff.flags, CANFD_BRS);
  EXPECT_EQ(ff.data[63], 0x5A);
  EXPECT_EQ(x.t->counters().frames_written, 2u);

  Fixture c;
  c.ops->mtu = static_cast<int>(CAN_MTU);
  ASSERT_TRUE(c.open());
  EXPECT_EQ(c.t->write(fd), WriteResult::kFailed);
  EXPECT_EQ(c.t->counters().write_errors, 1u);
}

TEST(SocketCan, ErrnoMapping) {
  Fixture x;
  ASSERT_TRUE(x.open());
  const CanFrame f = classic(0x80, {1, 2, 3});
  x.ops->write_results = {-EAGAIN, -ENOBUFS, -EINVAL, 4};
  EXPECT_EQ(x.t->write(f), WriteResult::kWouldBlock);
  EXPECT_EQ(x.t->write(f), WriteResult::kNoBuffers);
  EXPECT_EQ(x.t->write(f), WriteResult::kFailed);
  EXPECT_EQ(x.t->write(f), WriteResult::kFailed);  // short write
  const TransportCounters c = x.t->counters();
  EXPECT_EQ(c.would_block, 1u);
  EXPECT_EQ(c.no_buffers, 1u);
  EXPECT_EQ(c.write_errors, 2u);
  EXPECT_TRUE(x.t->link_up());
}

TEST(SocketCan, LinkLossAndReopen) {
  Fixture x;
  ASSERT_TRUE(x.open());
  const CanFrame f = classic(0x80, {1});
  x.ops->write_results = {-ENETDOWN};
  EXPECT_EQ(x.t->write(f), WriteResult::kLinkDown);
  EXPECT_FALSE(x.t->link_up());
  EXPECT_TRUE(x.ops->open_fds.empty());
  EXPECT_EQ(x.t->write(f), WriteResult::kLinkDown);
  EXPECT_NE(x.t->describe().find("link down"), std::string::npos);
  EXPECT_TRUE(x.t->can_faults(monotonic_us()) & SBP_CANFAULT_TX_LOSS);
  ASSERT_FALSE(x.events.empty());
  EXPECT_NE(x.events.back().find("link lost"), std::string::npos);

  // Still down: no reopen, and the probe socket is closed again.
  x.ops->up = false;
  const int64_t t0 = 10'000'000;
  x.t->service(t0);
  EXPECT_FALSE(x.t->link_up());
  EXPECT_TRUE(x.ops->open_fds.empty());
  // Up again, but within the reopen interval: wait.
  x.ops->up = true;
  x.ops->mtu = static_cast<int>(CAN_MTU);  // and its MTU changed meanwhile
  x.t->service(t0 + 50'000);
  EXPECT_FALSE(x.t->link_up());
  x.t->service(t0 + 100'000);
  EXPECT_TRUE(x.t->link_up());
  EXPECT_FALSE(x.t->fd_capable());
  EXPECT_EQ(x.t->counters().reopens, 1u);
  EXPECT_EQ(x.ops->binds.size(), 2u);
  EXPECT_NE(x.events.back().find("reopened"), std::string::npos);
  EXPECT_EQ(x.t->write(f), WriteResult::kOk);
  EXPECT_EQ(x.ops->open_fds.size(), 1u);
}

TEST(SocketCan, InterfaceRecreatedIsReopened) {
  Fixture x;
  ASSERT_TRUE(x.open());
  x.ops->write_results = {-ENXIO};
  EXPECT_EQ(x.t->write(classic(0x80, {1})), WriteResult::kLinkDown);
  x.t->service(monotonic_us() + 1'000'000);
  EXPECT_TRUE(x.t->link_up());
}

TEST(SocketCan, NetworkDownReportedOnReadIsIgnoredWhenTheLinkIsBack) {
  Fixture x;
  ASSERT_TRUE(x.open());
  x.ops->read_results = {-ENETDOWN};
  x.t->service(0);  // a quick down/up: the socket survives it
  EXPECT_TRUE(x.t->link_up());
  x.ops->up = false;
  x.ops->read_results = {-ENETDOWN};
  x.t->service(0);
  EXPECT_FALSE(x.t->link_up());
}

TEST(SocketCan, ErrorFramesBecomeFaultBits) {
  Fixture x;
  ASSERT_TRUE(x.open());
  const int64_t t = 50'000'000;
  EXPECT_EQ(x.t->can_faults(t), 0);
  x.ops->error_frame(CAN_ERR_BUSOFF);
  x.ops->error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_TX_PASSIVE);
  x.t->service(t);
  EXPECT_EQ(x.t->can_faults(t), SBP_CANFAULT_BUS_OFF | SBP_CANFAULT_ERROR_PASSIVE);
  x.ops->error_frame(CAN_ERR_RESTARTED);
  x.ops->error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_ACTIVE);
  x.t->service(t);
  EXPECT_EQ(x.t->can_faults(t), 0);
  x.ops->error_frame(CAN_ERR_CRTL, CAN_ERR_CRTL_RX_OVERFLOW);
  x.t->service(t);
  EXPECT_EQ(x.t->can_faults(t + 999'000), SBP_CANFAULT_CONTROLLER);  // held for fault_hold_ms
  EXPECT_EQ(x.t->can_faults(t + 1'000'000), 0);
  x.ops->error_frame(CAN_ERR_PROT | CAN_ERR_ACK);
  x.t->service(t + 2'000'000);
  EXPECT_EQ(x.t->can_faults(t + 2'000'000), SBP_CANFAULT_CONTROLLER);
  const TransportCounters c = x.t->counters();
  EXPECT_EQ(c.error_frames, 6u);
  EXPECT_EQ(c.bus_off, 1u);
  EXPECT_EQ(c.restarts, 1u);
  EXPECT_EQ(c.error_passive, 1u);
  EXPECT_EQ(c.controller_problems, 2u);
  int bus_off_events = 0;
  for (const std::string& e : x.events) bus_off_events += e.find("bus-off") != std::string::npos;
  EXPECT_EQ(bus_off_events, 2);  // entered, and "restarted after bus-off"
}

}  // namespace
}  // namespace synet::can
