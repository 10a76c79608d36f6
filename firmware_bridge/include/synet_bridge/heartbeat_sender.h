// Sends the heartbeat from its own thread at a fixed rate, whatever the
// producer (the inference loop) is doing, so the controller can tell "the
// runtime is alive but stuck" (STALLED) from "the runtime is gone" (no
// heartbeat: its timeout).
//
// The producer calls update() with its current state once per frame. When
// the state was not refreshed within stall_budget, the beat goes out as
// SBP_STATE_STALLED with SBP_FAULT_STALLED (a FAULT or SHUTDOWN state is
// kept as it is). Ticks are scheduled on absolute deadlines (no drift); after
// a pause longer than a period (the process was stopped) the schedule
// restarts from now instead of bursting.
//
// Thread-safety: update(), beats(), last_sent() from any thread; start() and
// stop() from the owner. The BridgeTx must outlive the sender.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <thread>

#include "synet/status.h"
#include "synet_bridge/bridge_tx.h"

namespace synet::can {

struct HeartbeatOptions {
  std::chrono::milliseconds period{50};         // 20 Hz
  std::chrono::milliseconds stall_budget{300};  // older state -> STALLED
  bool shutdown_beat = true;                    // stop() sends one SHUTDOWN beat
};

class HeartbeatSender {
 public:
  HeartbeatSender(BridgeTx& tx, HeartbeatOptions opt = {});
  ~HeartbeatSender();  // stop()
  HeartbeatSender(const HeartbeatSender&) = delete;
  HeartbeatSender& operator=(const HeartbeatSender&) = delete;

  // Starts the thread; the first beat goes out at once. InvalidArgument for a
  // non-positive period, RuntimeError if already running.
  Status start();
  void stop();

  // The producer's current state; marks it fresh.
  void update(const HeartbeatState& s);

  uint64_t beats() const;
  HeartbeatState last_sent() const;  // as queued, CAN faults included

 private:
  void run();
  void beat(std::chrono::steady_clock::time_point now);

  BridgeTx& tx_;
  HeartbeatOptions opt_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  HeartbeatState state_;
  std::chrono::steady_clock::time_point updated_;
  HeartbeatState last_sent_;
  uint64_t beats_ = 0;
  bool running_ = false, stopping_ = false;
  std::thread thread_;
};

}  // namespace synet::can
