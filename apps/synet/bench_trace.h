// Chrome trace (chrome://tracing, ui.perfetto.dev) of one profiled run: one
// complete ("X") event per node on the thread that called run().
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "bench_profile.h"

namespace synet::cli {

// `times_ns[n]` is node n's time in that run. The session records durations
// only, so events are laid end to end from ts 0: the small gaps between
// kernels (argument setup, the clock reads) are not shown. False and *error
// when the file cannot be written.
bool write_chrome_trace(const std::string& path, const std::vector<NodeLabel>& labels,
                        std::span<const int64_t> times_ns, const std::string& model_path, int threads,
                        std::string* error);

// The trace document itself (for tests and write_chrome_trace).
std::string chrome_trace_json(const std::vector<NodeLabel>& labels, std::span<const int64_t> times_ns,
                              const std::string& model_path, int threads);

}  // namespace synet::cli
