#include "synet_bridge/bridge_tx.h"

#include <algorithm>

namespace synet::can {

Expected<std::unique_ptr<BridgeTx>> BridgeTx::create(std::unique_ptr<Transport> transport, BridgeOptions opt) {
  if (!transport) return InvalidArgument("BridgeTx needs a transport");
  if (opt.grid_max_age_ms <= 0 || opt.service_interval_ms <= 0 || opt.backoff_us <= 0)
    return InvalidArgument("BridgeTx: intervals must be positive");
  std::unique_ptr<BridgeTx> tx(new BridgeTx(std::move(transport), opt));
  tx->thread_ = std::thread([p = tx.get()] { p->run(); });
  return tx;
}

BridgeTx::BridgeTx(std::unique_ptr<Transport> t, BridgeOptions opt)
    : opt_(opt),
      transport_(std::move(t)),
      queue_(TxQueueOptions{opt.command_capacity, int64_t{opt.grid_max_age_ms} * 1000}),
      grid_frames_(SBP_GRID_MAX_FRAMES + 1) {}

BridgeTx::~BridgeTx() {
  flush(std::chrono::milliseconds(100));
  {
    std::lock_guard<std::mutex> lk(mu_);
    stopping_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

GridLayout BridgeTx::layout_locked() const {
  if (opt_.grid_layout) return *opt_.grid_layout;
  return transport_->fd_capable() ? GridLayout::kFd : GridLayout::kClassic;
}

GridLayout BridgeTx::grid_layout() const {
  std::lock_guard<std::mutex> lk(mu_);
  return layout_locked();
}

Status BridgeTx::send_grid(const GridMessage& g) {
  {
    std::lock_guard<std::mutex> lk(mu_);
    auto n = encode_grid(g, layout_locked(), grid_seq_, grid_frames_, opt_.brs);
    if (!n.ok()) return n.status();
    queue_.push_grid(std::span<const CanFrame>(grid_frames_.data(), *n), monotonic_us());
    grid_seq_ = static_cast<uint8_t>(grid_seq_ + 1);
    grids_++;
  }
  wake_.notify_one();
  return Status::Ok();
}

void BridgeTx::send_stop(const StopState& s) {
  const CanFrame f = encode_command(s);
  {
    std::lock_guard<std::mutex> lk(mu_);
    queue_.push_command(f, s.stop, monotonic_us());
  }
  wake_.notify_one();
}

HeartbeatState BridgeTx::send_heartbeat(const HeartbeatState& h) {
  HeartbeatState out = h;
  {
    std::lock_guard<std::mutex> lk(mu_);
    const int64_t now = monotonic_us();
    out.can_faults = static_cast<uint8_t>(out.can_faults | can_faults_locked(now));
    queue_.push_heartbeat(encode_heartbeat(out), now);
  }
  wake_.notify_one();
  return out;
}

uint8_t BridgeTx::can_faults_locked(int64_t now_us) const {
  uint8_t bits = transport_->can_faults(now_us);
  if (now_us - queue_.last_drop_us() < int64_t{opt_.fault_hold_ms} * 1000) bits |= SBP_CANFAULT_TX_LOSS;
  return bits;
}

uint8_t BridgeTx::can_faults() const {
  std::lock_guard<std::mutex> lk(mu_);
  return can_faults_locked(monotonic_us());
}

BridgeStats BridgeTx::stats() const {
  std::lock_guard<std::mutex> lk(mu_);
  BridgeStats s;
  s.tx = queue_.counters();
  s.transport = transport_->counters();
  s.grids = grids_;
  s.can_faults = can_faults_locked(monotonic_us());
  s.pending = queue_.pending();
  return s;
}

std::string BridgeTx::describe() const {
  std::lock_guard<std::mutex> lk(mu_);
  return transport_->describe();
}

bool BridgeTx::flush(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lk(mu_);
  wake_.notify_all();
  return drained_.wait_for(lk, timeout, [&] { return queue_.empty(); });
}

void BridgeTx::run() {
  using std::chrono::microseconds;
  using std::chrono::milliseconds;
  std::unique_lock<std::mutex> lk(mu_);
  int64_t last_service = 0;
  const int64_t service_us = int64_t{opt_.service_interval_ms} * 1000;
  while (!stopping_) {
    int64_t now = monotonic_us();
    if (now - last_service >= service_us) {
      transport_->service(now);
      last_service = now;
    }
    const PumpResult r = queue_.pump(*transport_, sealer_, now);
    if (queue_.empty()) drained_.notify_all();
    switch (r) {
      case PumpResult::kMore:
        // Let producers in between bursts (a new STOP goes first).
        lk.unlock();
        std::this_thread::yield();
        lk.lock();
        break;
      case PumpResult::kIdle:
        wake_.wait_for(lk, milliseconds(opt_.service_interval_ms),
                       [&] { return stopping_ || !queue_.empty(); });
        break;
      case PumpResult::kBlocked:
        // Only this thread touches the transport's socket, so polling it unlocked is safe.
        lk.unlock();
        transport_->wait_writable(2);
        lk.lock();
        break;
      case PumpResult::kBackoff:
        wake_.wait_for(lk, microseconds(opt_.backoff_us));
        break;
      case PumpResult::kLinkDown:
        wake_.wait_for(lk, milliseconds(opt_.service_interval_ms), [&] { return stopping_; });
        last_service = 0;  // let service() try to reopen (it rate-limits itself)
        break;
    }
  }
}

}  // namespace synet::can
