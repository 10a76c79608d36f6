// BridgeTx: the robot computer's side of the bridge. Takes grids, STOP/GO
// decisions and heartbeats, encodes them, and sends them over a Transport
// from its own transmit thread.
//
//   auto t = synet::can::open_transport("can0");               // or "log:run.log"
//   auto tx = synet::can::BridgeTx::create(std::move(*t));
//   (*tx)->send_stop({.stop = false, .source_frame = n});       // every frame
//   (*tx)->send_grid({.rows = 16, .cols = 16, .source_frame = n, .cells = cells});
//   // heartbeats: HeartbeatSender (heartbeat_sender.h) calls send_heartbeat()
//
// Thread-safety: every public function may be called from any thread.
// send_*() never wait for the bus: they encode, queue (TxQueue's priorities
// and drop rules) and wake the transmit thread, which does the
// non-blocking writes, polls, backs off after ENOBUFS, reads error frames
// and reopens a lost interface. No heap allocation after create() on the
// send paths except for error Status messages.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "synet/status.h"
#include "synet_bridge/messages.h"
#include "synet_bridge/transport.h"
#include "synet_bridge/tx_queue.h"

namespace synet::can {

struct BridgeOptions {
  // Grid layout; unset: CAN FD whenever the transport can send FD right now.
  std::optional<GridLayout> grid_layout;
  bool brs = true;  // bit-rate switch on FD frames
  size_t command_capacity = 8;
  int grid_max_age_ms = 200;      // unsent grid frames older than this are dropped
  int service_interval_ms = 10;   // error frames / link checks while idle
  int backoff_us = 500;           // pause after ENOBUFS (poll cannot tell when the queue drains)
  int fault_hold_ms = 1000;       // SBP_CANFAULT_TX_LOSS stays set this long after a drop
};

struct BridgeStats {
  TxCounters tx;
  TransportCounters transport;
  uint64_t grids = 0;       // grids queued
  uint8_t can_faults = 0;   // SBP_CANFAULT_* now
  size_t pending = 0;       // frames waiting
};

class BridgeTx {
 public:
  static Expected<std::unique_ptr<BridgeTx>> create(std::unique_ptr<Transport> transport, BridgeOptions opt = {});
  // Gives queued frames up to 100 ms, then stops the transmit thread.
  ~BridgeTx();
  BridgeTx(const BridgeTx&) = delete;
  BridgeTx& operator=(const BridgeTx&) = delete;

  // InvalidArgument for a grid that cannot be encoded; otherwise OK (a grid
  // may still be dropped later as stale: see stats()).
  Status send_grid(const GridMessage& g);
  void send_stop(const StopState& s);
  // Sends `h` with the transport's CAN fault bits added; returns what was queued.
  HeartbeatState send_heartbeat(const HeartbeatState& h);

  // Waits until everything queued has been written (true) or the timeout passed.
  bool flush(std::chrono::milliseconds timeout);
  // SBP_CANFAULT_* now (transport state + recent drops).
  uint8_t can_faults() const;
  BridgeStats stats() const;
  std::string describe() const;
  // The layout the next grid will use.
  GridLayout grid_layout() const;

 private:
  BridgeTx(std::unique_ptr<Transport> t, BridgeOptions opt);
  void run();
  uint8_t can_faults_locked(int64_t now_us) const;
  GridLayout layout_locked() const;

  BridgeOptions opt_;
  mutable std::mutex mu_;
  std::condition_variable wake_;     // new frames or stop
  std::condition_variable drained_;  // the queue ran empty
  std::unique_ptr<Transport> transport_;
  TxQueue queue_;
  FrameSealer sealer_;
  std::vector<CanFrame> grid_frames_;  // encode buffer, sized once
  uint8_t grid_seq_ = 0;
  uint64_t grids_ = 0;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace synet::can
