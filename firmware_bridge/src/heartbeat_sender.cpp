#include "synet_bridge/heartbeat_sender.h"

namespace synet::can {

using Clock = std::chrono::steady_clock;

HeartbeatSender::HeartbeatSender(BridgeTx& tx, HeartbeatOptions opt) : tx_(tx), opt_(opt) {}

HeartbeatSender::~HeartbeatSender() { stop(); }

Status HeartbeatSender::start() {
  if (opt_.period.count() <= 0) return InvalidArgument("heartbeat period must be positive");
  std::lock_guard<std::mutex> lk(mu_);
  if (running_) return RuntimeError("heartbeat sender already running");
  running_ = true;
  stopping_ = false;
  updated_ = Clock::now();  // a producer that never reports stalls after one budget
  thread_ = std::thread([this] { run(); });
  return Status::Ok();
}

void HeartbeatSender::stop() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    if (!running_) return;
    stopping_ = true;
  }
  cv_.notify_all();
  thread_.join();
  std::lock_guard<std::mutex> lk(mu_);
  running_ = false;
  if (opt_.shutdown_beat) {
    HeartbeatState s = state_;
    s.state = RuntimeState::kShutdown;
    last_sent_ = tx_.send_heartbeat(s);
    beats_++;
  }
}

void HeartbeatSender::update(const HeartbeatState& s) {
  std::lock_guard<std::mutex> lk(mu_);
  state_ = s;
  updated_ = Clock::now();
}

uint64_t HeartbeatSender::beats() const {
  std::lock_guard<std::mutex> lk(mu_);
  return beats_;
}

HeartbeatState HeartbeatSender::last_sent() const {
  std::lock_guard<std::mutex> lk(mu_);
  return last_sent_;
}

void HeartbeatSender::beat(Clock::time_point now) {
  HeartbeatState s;
  {
    std::lock_guard<std::mutex> lk(mu_);
    s = state_;
    const bool fresh = now - updated_ <= opt_.stall_budget;
    if (!fresh && (s.state == RuntimeState::kOk || s.state == RuntimeState::kBoot)) {
      s.state = RuntimeState::kStalled;
      s.faults = static_cast<uint8_t>(s.faults | SBP_FAULT_STALLED);
    }
  }
  // Queues and returns at once: a slow bus never delays the schedule.
  const HeartbeatState sent = tx_.send_heartbeat(s);
  std::lock_guard<std::mutex> lk(mu_);
  last_sent_ = sent;
  beats_++;
}

void HeartbeatSender::run() {
  Clock::time_point next = Clock::now();
  for (;;) {
    beat(Clock::now());
    next += opt_.period;
    const Clock::time_point now = Clock::now();
    if (now > next + opt_.period) next = now + opt_.period;  // woke far too late: restart the schedule
    std::unique_lock<std::mutex> lk(mu_);
    if (cv_.wait_until(lk, next, [&] { return stopping_; })) return;
  }
}

}  // namespace synet::can
