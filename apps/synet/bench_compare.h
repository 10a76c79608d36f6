// `synet bench --compare`: the same model in SyNeT-RT, OpenCV DNN (in
// process) and ONNX Runtime (child process), timed in interleaved blocks
// (k synet runs, k OpenCV runs, k ORT runs, repeat) so that drift in machine
// load hits all three alike, with a short idle gap before each block so that
// one engine's spinning workers do not slow the next one's first runs.
// `--baseline MODEL` adds a second SyNeT-RT session to the rotation (an INT8
// file against its FP32 one), so both ratios come from the same run.
#pragma once

#include <cstdio>
#include <string>
#include <vector>

#include "bench_stats.h"
#include "synet/synet.h"

namespace synet::cli {

struct CompareOptions {
  std::string onnx_path;
  int threads = 1;
  long long runs = 20;
  long long warmup = 3;
  int block = 5;
  // Idle time before each framework's block: the one that ran before may
  // leave worker threads spinning (ONNX Runtime's and OpenCV's pools spin
  // after a parallel section), which would land on the next block's first
  // runs. 0 turns it off.
  int settle_ms = 20;
  // --without opencv / ort: leave that framework out of the rotation (it is
  // reported as left out). OpenCV DNN runs in this process, and on some
  // models synet's own blocks ran slower beside it (docs/benchmarks.md).
  bool with_opencv = true;
  bool with_ort = true;
  std::string node = "node";
  std::string ort_script;  // "" = find_ort_script()
  // A second synet session (same input names and shapes, inputs already
  // filled), timed in its own block after synet's; reported as
  // "synet baseline" with `baseline_label` as its version column.
  Session* baseline = nullptr;
  std::string baseline_label;
};

struct FrameworkResult {
  std::string name;     // "synet", "OpenCV DNN", "ONNX Runtime", "synet baseline"
  std::string version;
  bool ok = false;
  std::string error;    // why it is missing or stopped
  std::vector<double> ms;
  LatencyStats stats;
  int block = 0;  // runs per interleaved block, for block_ratios
};

// Results in the order synet, OpenCV DNN, ONNX Runtime[, synet baseline]. synet
// (and the baseline) has already had
// its warm-up; the others get `warmup` runs before timing starts. A framework
// that fails to load or run is reported in its result and the rest go on;
// false (and *error) only when synet itself fails.
bool run_compare(Session& session, const Model& model, const CompareOptions& options,
                 std::vector<FrameworkResult>* results, std::string* error);

// p50/p90/p99 per framework and the ratios synet/ORT, synet/OpenCV and
// synet/baseline (below 1: synet is faster).
void print_compare(const std::vector<FrameworkResult>& results, std::FILE* f);
std::string compare_json(const std::vector<FrameworkResult>& results);

}  // namespace synet::cli
