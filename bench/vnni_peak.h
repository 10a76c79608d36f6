// Measures this machine's INT8 dot-product throughput (vpdpbusd on zmm when
// the CPU has AVX-512 VNNI, else the AVX-VNNI ymm form, else 0) with a
// register-resident loop of independent accumulators, so the INT8 benchmarks
// print "% of peak" for the CPU they run on. One op = one multiply or add
// (a MAC is 2 ops), as GOP/s figures usually count.
#pragma once

#include "peak_loop.h"  // thread_cpu_seconds()

namespace synet::bench {

struct DotPeak {
  const char* isa = "none";
  double gops_1t = 0;
  double gops_2t = 0;  // two threads at once (0 on a 1-core machine)
  // GOP per second of the calling thread's own CPU time (one thread): time
  // the thread was preempted by other tenants of a shared machine does not
  // count (this VM has no cycle counter to do better).
  double gops_cpu_1t = 0;
};

DotPeak measure_dot_peak(double seconds = 0.5);
double peak_gops(const DotPeak& p, int threads);

}  // namespace synet::bench
