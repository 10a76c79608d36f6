#include "capture_thread.h"

#include <utility>

namespace synet::app {

CaptureThread::CaptureThread(std::unique_ptr<FrameSource> src, bool lossless)
    : src_(std::move(src)), lossless_(lossless && !src_->is_live()) {}

CaptureThread::~CaptureThread() { stop(); }

void CaptureThread::start() {
  if (!thread_.joinable()) thread_ = std::thread([this] { loop(); });
}

void CaptureThread::stop() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
  // A blocking camera read returns within a frame period; then the loop sees stop_.
  if (thread_.joinable()) thread_.join();
}

std::string CaptureThread::last_error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return last_error_;
}

void CaptureThread::loop() {
  cv::Mat work;
  uint64_t seq = 0;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(mu_);
      if (lossless_) cv_.wait(lock, [&] { return slot_taken_ || stop_; });
      if (stop_) return;
    }
    std::string err;
    const ReadResult r = src_->read(&work, &err);
    if (r == ReadResult::kError) {
      errors_.fetch_add(1);
      std::lock_guard<std::mutex> lock(mu_);
      last_error_ = err;
      // Cameras are retried (the consumer's timeout turns a lasting failure
      // into a camera-stall fault); an unreadable file is skipped.
      continue;
    }
    std::lock_guard<std::mutex> lock(mu_);
    if (r == ReadResult::kEnd) {
      ended_ = true;
      cv_.notify_all();
      return;
    }
    if (!slot_taken_) dropped_.fetch_add(1);
    std::swap(slot_.image, work);  // the old slot buffer is reused for the next read
    slot_.seq = ++seq;
    slot_.stamp = SteadyClock::now();
    slot_.wall_us = std::chrono::duration_cast<std::chrono::microseconds>(
                        std::chrono::system_clock::now().time_since_epoch()).count();
    slot_taken_ = false;
    captured_.fetch_add(1);
    cv_.notify_all();
  }
}

WaitResult CaptureThread::wait_newest(uint64_t after_seq, std::chrono::milliseconds timeout, Frame* out) {
  std::unique_lock<std::mutex> lock(mu_);
  const bool ready = cv_.wait_for(lock, timeout, [&] { return (!slot_taken_ && slot_.seq > after_seq) || ended_ || stop_; });
  if (!slot_taken_ && slot_.seq > after_seq) {
    std::swap(out->image, slot_.image);  // hand the consumer's old buffer back to the slot
    out->seq = slot_.seq;
    out->stamp = slot_.stamp;
    out->wall_us = slot_.wall_us;
    slot_taken_ = true;
    cv_.notify_all();  // a lossless reader may continue
    return WaitResult::kFrame;
  }
  if (ended_ || stop_) return WaitResult::kEnd;
  (void)ready;
  return WaitResult::kTimeout;
}

}  // namespace synet::app
