#include "bench_floor.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "fma_peak.h"
#include "thread_pool.h"

namespace synet::cli {

namespace {

std::atomic<double> g_sink{0};  // keeps the loop's result alive

}  // namespace

FloorLoop::FloorLoop(int threads)
    : isa_(bench::fma_loop().isa), fn_(bench::fma_loop().fn), threads_(std::max(1, threads)),
      pool_(std::make_unique<ThreadPool>(threads_)) {}

FloorLoop::~FloorLoop() = default;

double FloorLoop::run_ms() {
  const bench::PeakLoopFn fn = fn_;
  const long long iters = iters_;
  const auto t0 = std::chrono::steady_clock::now();
  pool_->parallel_for(threads_, [&](int64_t begin, int64_t end) {
    double s = 0;
    for (int64_t t = begin; t < end; ++t) s += fn(iters);
    g_sink.store(g_sink.load(std::memory_order_relaxed) + s, std::memory_order_relaxed);
  });
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void FloorLoop::settle() { std::this_thread::sleep_for(std::chrono::microseconds(2 * ThreadPool::kSpinMicros)); }

void FloorLoop::calibrate(double target_ms) {
  target_ms = std::max(target_ms, 0.01);
  // Double until a run takes a quarter of the target, then scale; the
  // fastest of three tries at the final size sets the rate, since on a
  // shared machine preemption only ever makes a try slower.
  iters_ = 1 << 10;
  double ms = run_ms();
  while (ms < target_ms / 4 && iters_ < (1LL << 40)) {
    iters_ *= 2;
    ms = run_ms();
  }
  for (int round = 0; round < 2; ++round) {
    const double scale = target_ms / std::max(ms, 1e-6);
    iters_ = std::max(1LL, static_cast<long long>(std::llround(static_cast<double>(iters_) * scale)));
    ms = std::min({run_ms(), run_ms(), run_ms()});
  }
}

}  // namespace synet::cli
