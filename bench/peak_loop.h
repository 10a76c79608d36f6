// The harness fma_peak.cpp and vnni_peak.cpp share: runs a register-resident
// throughput loop (fn(iters) does `ops_per_iter` operations per iteration)
// on 1 and 2 threads at once and keeps the best of a few short runs: on a
// shared machine preemption only ever lowers a run, so the maximum is the
// closest to the real peak.
#pragma once

#include <cstdint>

namespace synet::bench {

using PeakLoopFn = double (*)(int64_t iters);

struct PeakResult {
  double per_s_1t = 0;  // operations per second, one thread
  double per_s_2t = 0;  // summed over two threads at once (0 on a 1-core machine)
};

// About `seconds` in all per thread count.
PeakResult measure_peak_loop(PeakLoopFn fn, double ops_per_iter, double seconds);

// Operations per second of the calling thread's own CPU time, one thread:
// time the thread was preempted by other tenants of a shared machine does
// not count (a VM without a cycle counter cannot do better).
double measure_peak_loop_cpu_time(PeakLoopFn fn, double ops_per_iter);

// The calling thread's CPU time in seconds (CLOCK_THREAD_CPUTIME_ID).
double thread_cpu_seconds();

// A measured peak for `threads` threads (more than 2 scale the 2-thread figure).
inline double peak_for_threads(const PeakResult& p, int threads) {
  if (threads <= 1) return p.per_s_1t;
  if (p.per_s_2t == 0) return p.per_s_1t * threads;
  return p.per_s_2t * threads / 2.0;
}

}  // namespace synet::bench
