// Transmit policy: what goes first, what is retried, what may be dropped.
//
//  - Commands (STOP/GO) go first, in order, and are retried until written.
//    A STOP is never dropped. When the command queue is full, or when a newer
//    command arrives, queued GO commands are dropped (superseded); if the
//    queue holds only STOPs, the oldest STOP gives way to the new command,
//    so the newest STOP always stays queued ahead of it.
//  - Heartbeats next; only the newest unsent heartbeat is kept.
//  - Grid frames last. A new grid replaces the unsent rest of the previous
//    one (stale), and a grid older than grid_max_age_us or one caught by a
//    link loss is dropped. The receiver then drops the incomplete grid; the
//    rolling counters are stamped at write time, so drops leave no gaps.
//
// Storage is allocated once in the constructor. Not thread-safe (BridgeTx locks).
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "synet_bridge/messages.h"
#include "synet_bridge/transport.h"

namespace synet::can {

struct TxQueueOptions {
  size_t command_capacity = 8;
  int64_t grid_max_age_us = 200'000;
};

struct TxCounters {
  uint64_t sent = 0;
  uint64_t commands_superseded = 0;  // GO (or older STOP behind a newer one) dropped
  uint64_t heartbeats_superseded = 0;
  uint64_t grid_frames_superseded = 0;  // unsent when a newer grid came
  uint64_t grid_frames_stale = 0;       // older than grid_max_age_us
  uint64_t grid_frames_link_down = 0;
  uint64_t frames_failed = 0;  // the transport refused the frame itself
  uint64_t retries = 0;        // writes refused with EAGAIN / ENOBUFS (frame kept)
};

enum class PumpResult : uint8_t {
  kIdle,      // nothing left to send
  kMore,      // the frame budget ran out with frames left
  kBlocked,   // EAGAIN: wait_writable() and pump again
  kBackoff,   // ENOBUFS: sleep briefly and pump again
  kLinkDown,  // wait for service() to reopen
};

class TxQueue {
 public:
  explicit TxQueue(TxQueueOptions opt = {});

  void push_command(const CanFrame& f, bool is_stop, int64_t now_us);
  void push_heartbeat(const CanFrame& f, int64_t now_us);
  // Copies the frames of one grid (header first); replaces any unsent grid.
  void push_grid(std::span<const CanFrame> frames, int64_t now_us);

  // Writes queued frames in priority order until the queue is empty, the
  // transport refuses, or max_frames were written. Seals each frame.
  PumpResult pump(Transport& t, FrameSealer& sealer, int64_t now_us, size_t max_frames = 64);

  bool empty() const { return pending() == 0; }
  size_t pending() const { return commands_.size() + (heartbeat_pending_ ? 1 : 0) + (grid_.size() - grid_next_); }
  size_t pending_commands() const { return commands_.size(); }
  const TxCounters& counters() const { return counters_; }
  // Time of the last safety-relevant drop, for the TX-loss fault bit: a STOP
  // pushed out of a full queue, a heartbeat never sent, an unsendable frame, a
  // grid cut by a link loss. Superseded GOs and shed grids do not count.
  // INT64_MIN / 4 (far past) if none.
  int64_t last_drop_us() const { return last_drop_us_; }

 private:
  struct Command {
    CanFrame frame;
    bool stop = false;
  };
  void drop_grid(uint64_t TxCounters::*counter, int64_t now_us);

  TxQueueOptions opt_;
  std::vector<Command> commands_;  // FIFO, at most command_capacity (reserved: never reallocates)
  CanFrame heartbeat_;
  bool heartbeat_pending_ = false;
  std::vector<CanFrame> grid_;  // capacity SBP_GRID_MAX_FRAMES + 1
  size_t grid_next_ = 0;
  int64_t grid_time_us_ = 0;
  TxCounters counters_;
  int64_t last_drop_us_;
};

}  // namespace synet::can
