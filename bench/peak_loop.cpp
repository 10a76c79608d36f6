#include "peak_loop.h"

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <thread>
#include <vector>

namespace synet::bench {

namespace {

std::atomic<double> g_sink{0};  // keeps the loops' results alive

// Summed over `threads` threads running the loop at once.
double measure(PeakLoopFn fn, double ops_per_iter, int threads, double seconds) {
  using clock = std::chrono::steady_clock;
  // Calibrate the iteration count on one thread.
  int64_t iters = 1 << 16;
  for (;;) {
    const auto t0 = clock::now();
    g_sink = g_sink + fn(iters);
    const double dt = std::chrono::duration<double>(clock::now() - t0).count();
    if (dt > seconds / 4) {
      iters = static_cast<int64_t>(static_cast<double>(iters) * seconds / dt);
      break;
    }
    iters *= 2;
  }
  std::vector<double> rate(static_cast<size_t>(threads));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      const auto t0 = clock::now();
      g_sink = g_sink + fn(iters);
      const double dt = std::chrono::duration<double>(clock::now() - t0).count();
      rate[static_cast<size_t>(t)] = static_cast<double>(iters) * ops_per_iter / dt;
    });
  for (auto& th : pool) th.join();
  double sum = 0;
  for (double r : rate) sum += r;
  return sum;
}

constexpr int kRuns = 5;

}  // namespace

PeakResult measure_peak_loop(PeakLoopFn fn, double ops_per_iter, double seconds) {
  PeakResult p;
  for (int r = 0; r < kRuns; ++r) {
    p.per_s_1t = std::max(p.per_s_1t, measure(fn, ops_per_iter, 1, seconds / kRuns));
    if (std::thread::hardware_concurrency() >= 2)
      p.per_s_2t = std::max(p.per_s_2t, measure(fn, ops_per_iter, 2, seconds / kRuns));
  }
  return p;
}

double measure_peak_loop_cpu_time(PeakLoopFn fn, double ops_per_iter) {
  double best = 0;
  for (int r = 0; r < kRuns; ++r) {
    constexpr int64_t kIters = 1 << 20;
    const double t0 = thread_cpu_seconds();
    g_sink = g_sink + fn(kIters);
    const double dt = thread_cpu_seconds() - t0;
    if (dt > 0) best = std::max(best, static_cast<double>(kIters) * ops_per_iter / dt);
  }
  return best;
}

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace synet::bench
