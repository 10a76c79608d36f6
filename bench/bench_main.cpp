#include "bench_main.h"

#include <benchmark/benchmark.h>

#include <cstdio>

#include "platform/cpu_features.h"

namespace synet::bench {

int run_benchmarks(int argc, char** argv, FmaPeak* peak, void (*register_all)(), void (*print_header)()) {
  *peak = measure_fma_peak();
  std::printf("CPU: %s\n", cpu_features().summary().c_str());
  std::printf("FMA peak (%s): %.1f GFLOP/s on 1 thread, %.1f GFLOP/s on 2 threads\n", peak->isa, peak->gflops_1t,
              peak->gflops_2t);
  if (print_header != nullptr) print_header();
  benchmark::Initialize(&argc, argv);
  register_all();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}

}  // namespace synet::bench
