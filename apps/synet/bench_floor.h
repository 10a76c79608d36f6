// `synet bench --floor`: the machine's own run-to-run spread, measured in the
// same minutes as the model's. A fixed register-only FMA loop (bench/
// fma_peak.h: no memory traffic, no allocation) sized to the model's latency
// runs on the same number of threads, through the runtime's thread pool,
// after every timed model run. Its p99 / p50 is what preemption and the
// host's clock changes alone do to a constant amount of work; a model's
// p99 / p50 cannot be expected to beat it on that machine.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace synet {
class ThreadPool;
}

namespace synet::cli {

class FloorLoop {
 public:
  explicit FloorLoop(int threads);
  ~FloorLoop();
  FloorLoop(const FloorLoop&) = delete;
  FloorLoop& operator=(const FloorLoop&) = delete;

  // Sizes one run to about `target_ms` (the model's latency) from a few
  // timed tries; target_ms must be positive.
  void calibrate(double target_ms);
  // One run on every thread at once; wall-clock milliseconds.
  double run_ms();
  // Sleeps past the thread pools' idle spin (ThreadPool::kSpinMicros), so the
  // run that follows has the cores to itself.
  static void settle();

  const char* isa() const { return isa_; }
  int threads() const { return threads_; }
  long long iters() const { return iters_; }

 private:
  const char* isa_;
  double (*fn_)(int64_t iters);  // bench::PeakLoopFn
  int threads_;
  long long iters_ = 1;
  std::unique_ptr<ThreadPool> pool_;
};

}  // namespace synet::cli
