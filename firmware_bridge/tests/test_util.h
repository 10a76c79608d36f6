// Helpers shared by the bridge tests: a scriptable Transport and frame helpers.
#pragma once

#include <atomic>
#include <chrono>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "sbd_decoder.h"
#include "sbp_crc8.h"
#include "synet_bridge/messages.h"
#include "synet_bridge/transport.h"

namespace synet::can::test {

// Records written frames; results of the next writes can be scripted.
class FakeTransport final : public Transport {
 public:
  bool fd = true;
  uint8_t faults = 0;
  std::vector<CanFrame> written;
  std::deque<WriteResult> script;  // consumed one per write(); empty = kOk
  std::atomic<int> service_calls{0};
  std::atomic<bool> blocked{false};  // every write returns kWouldBlock while set
  mutable std::mutex mu;  // for tests that read `written` while BridgeTx runs

  bool fd_capable() const override { return fd; }
  WriteResult write(const CanFrame& f) override {
    std::lock_guard<std::mutex> lk(mu);
    if (blocked) return WriteResult::kWouldBlock;
    if (!script.empty()) {
      const WriteResult r = script.front();
      script.pop_front();
      if (r != WriteResult::kOk) return r;
    }
    written.push_back(f);
    return WriteResult::kOk;
  }
  void wait_writable(int) override { std::this_thread::sleep_for(std::chrono::milliseconds(1)); }
  void service(int64_t) override { service_calls++; }
  uint8_t can_faults(int64_t) const override { return faults; }
  TransportCounters counters() const override { return {}; }
  std::string describe() const override { return "fake"; }
  std::vector<CanFrame> frames() const {
    std::lock_guard<std::mutex> lk(mu);
    return written;
  }
};

// Seals `f` with an explicit counter (tests that forge frames).
inline CanFrame sealed(CanFrame f, uint8_t counter) {
  sbp_seal(f.id, f.data.data(), f.len, counter);
  return f;
}

inline sbd_result feed(sbd_decoder& d, const CanFrame& f, uint32_t now) {
  return sbd_on_frame(&d, f.id, f.data.data(), f.len, now);
}

}  // namespace synet::can::test
