#include "synet_bridge/tx_queue.h"

#include <algorithm>
#include <climits>

namespace synet::can {

TxQueue::TxQueue(TxQueueOptions opt) : opt_(opt), last_drop_us_(INT64_MIN / 4) {
  opt_.command_capacity = std::max<size_t>(opt_.command_capacity, 1);
  commands_.reserve(opt_.command_capacity);
  grid_.reserve(SBP_GRID_MAX_FRAMES + 1);
}

void TxQueue::push_command(const CanFrame& f, bool is_stop, int64_t now_us) {
  // The new command makes every queued GO obsolete.
  const auto before = commands_.size();
  std::erase_if(commands_, [](const Command& c) { return !c.stop; });
  if (commands_.size() == opt_.command_capacity) {
    // All STOPs and none written for a whole queue: the bus is not taking
    // commands, which the controller must hear about. The newest STOP stays.
    commands_.erase(commands_.begin());
    last_drop_us_ = now_us;
  }
  counters_.commands_superseded += before - commands_.size();
  commands_.push_back({f, is_stop});
}

void TxQueue::push_heartbeat(const CanFrame& f, int64_t now_us) {
  if (heartbeat_pending_) {
    counters_.heartbeats_superseded++;
    last_drop_us_ = now_us;
  }
  heartbeat_ = f;
  heartbeat_pending_ = true;
}

void TxQueue::drop_grid(uint64_t TxCounters::*counter, int64_t now_us) {
  const size_t left = grid_.size() - grid_next_;
  if (left == 0) return;
  counters_.*counter += left;
  // A newer or too old grid replacing the rest of one is the designed way to
  // shed load (the controller drops the incomplete grid), not a loss of
  // anything safety-relevant; only a link loss counts as one.
  if (counter == &TxCounters::grid_frames_link_down) last_drop_us_ = now_us;
  grid_.clear();
  grid_next_ = 0;
}

void TxQueue::push_grid(std::span<const CanFrame> frames, int64_t now_us) {
  drop_grid(&TxCounters::grid_frames_superseded, now_us);
  grid_.clear();
  grid_next_ = 0;
  const size_t n = std::min(frames.size(), grid_.capacity());
  grid_.insert(grid_.end(), frames.begin(), frames.begin() + static_cast<std::ptrdiff_t>(n));
  grid_time_us_ = now_us;
}

PumpResult TxQueue::pump(Transport& t, FrameSealer& sealer, int64_t now_us, size_t max_frames) {
  for (size_t written = 0; written < max_frames;) {
    const CanFrame* next = nullptr;
    if (!commands_.empty()) {
      next = &commands_.front().frame;
    } else if (heartbeat_pending_) {
      next = &heartbeat_;
    } else if (grid_next_ < grid_.size()) {
      if (now_us - grid_time_us_ > opt_.grid_max_age_us) {
        drop_grid(&TxCounters::grid_frames_stale, now_us);
        continue;
      }
      next = &grid_[grid_next_];
    } else {
      return PumpResult::kIdle;
    }

    CanFrame out = *next;
    sealer.seal(out);
    const WriteResult r = t.write(out);
    if (r == WriteResult::kWouldBlock || r == WriteResult::kNoBuffers) {
      counters_.retries++;
      return r == WriteResult::kWouldBlock ? PumpResult::kBlocked : PumpResult::kBackoff;
    }
    if (r == WriteResult::kLinkDown) {
      drop_grid(&TxCounters::grid_frames_link_down, now_us);
      return PumpResult::kLinkDown;
    }
    if (r == WriteResult::kOk) {
      sealer.advance(out.id);
      counters_.sent++;
      ++written;
    } else {
      counters_.frames_failed++;  // unsendable as it is: retrying cannot help
      last_drop_us_ = now_us;
    }
    if (!commands_.empty()) {
      commands_.erase(commands_.begin());
    } else if (heartbeat_pending_) {
      heartbeat_pending_ = false;
    } else {
      ++grid_next_;
    }
  }
  return empty() ? PumpResult::kIdle : PumpResult::kMore;
}

}  // namespace synet::can
