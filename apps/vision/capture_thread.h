// Capture on its own thread, handing on only the newest frame: a one-slot
// mailbox, so a slow consumer sees fresh frames and never a growing queue.
// A frame replaced before anyone took it counts as dropped. Buffers are
// swapped, not copied, so steady-state capture does not allocate.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "frame_source.h"

namespace synet::app {

using SteadyClock = std::chrono::steady_clock;

struct Frame {
  cv::Mat image;
  uint64_t seq = 0;                // 1, 2, ... in capture order
  SteadyClock::time_point stamp;   // when capture returned it
  int64_t wall_us = 0;             // the same moment on the wall clock (for logs
                                   // compared with other processes, e.g. a CAN listener)
};

enum class WaitResult { kFrame, kTimeout, kEnd };

class CaptureThread {
 public:
  // lossless: wait for the consumer to take each frame before reading the
  // next (files replayed as fast as they are processed: every frame is
  // seen, none dropped). Live sources never wait.
  explicit CaptureThread(std::unique_ptr<FrameSource> src, bool lossless = false);
  ~CaptureThread();
  CaptureThread(const CaptureThread&) = delete;
  CaptureThread& operator=(const CaptureThread&) = delete;

  void start();
  void stop();
  // The newest frame with seq > after_seq, waiting up to `timeout`.
  WaitResult wait_newest(uint64_t after_seq, std::chrono::milliseconds timeout, Frame* out);

  uint64_t captured() const { return captured_.load(); }
  uint64_t dropped() const { return dropped_.load(); }
  uint64_t read_errors() const { return errors_.load(); }
  std::string last_error() const;
  const FrameSource& source() const { return *src_; }

 private:
  void loop();
  std::unique_ptr<FrameSource> src_;
  bool lossless_;
  std::thread thread_;
  mutable std::mutex mu_;
  std::condition_variable cv_;
  Frame slot_;
  bool slot_taken_ = true;
  bool ended_ = false;
  bool stop_ = false;
  std::string last_error_;
  std::atomic<uint64_t> captured_{0}, dropped_{0}, errors_{0};
};

}  // namespace synet::app
