// The shared main() of the benchmark programs: measure this machine's FMA
// peak, print it with the CPU summary (so every figure comes with the
// machine that produced it), print the program's own header lines, then run
// what register_all() registered with Google Benchmark.
#pragma once

#include "fma_peak.h"

namespace synet::bench {

int run_benchmarks(int argc, char** argv, FmaPeak* peak, void (*register_all)(), void (*print_header)() = nullptr);

}  // namespace synet::bench
