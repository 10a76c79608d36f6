// Measures this machine's FP32 FMA throughput with a small register-resident
// loop (independent accumulators, no memory traffic), so benchmarks can print
// "% of peak" for the CPU they actually run on rather than a spec-sheet number.
#pragma once

#include "peak_loop.h"

namespace synet::bench {

// The loop measure_fma_peak times, for the widest vector FMA this CPU has:
// fn(iters) runs iters x flops_per_iter floating-point operations from
// registers only. `synet bench --floor` times it beside a model's runs.
struct FmaLoop {
  const char* isa = "scalar";
  PeakLoopFn fn = nullptr;
  double flops_per_iter = 0;
};
FmaLoop fma_loop();

struct FmaPeak {
  const char* isa = "scalar";  // widest vector FMA the loop used
  double gflops_1t = 0;        // one thread
  double gflops_2t = 0;        // two threads at once (0 on a 1-core machine)
};

// Best of a few runs, about `seconds` in all per thread count.
FmaPeak measure_fma_peak(double seconds = 0.5);

// The measured peak for `threads` threads (1 or 2; more scale the 2-thread figure).
double peak_gflops(const FmaPeak& p, int threads);

}  // namespace synet::bench
