// ONNX Runtime as a comparison point for `synet bench --compare`: the node
// script bench/ort/ort_bench.mjs (onnxruntime-node) runs as a child process
// in --serve mode, so blocks of ORT runs interleave with ours.
#pragma once

#include <sys/types.h>

#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "bench_inputs.h"

namespace synet::cli {

struct OrtOptions {
  std::string node = "node";  // the node executable (PATH lookup)
  std::string script;         // empty: find_ort_script()
  std::string model;          // .onnx
  int threads = 1;
  long long warmup = 3;
  std::vector<SavedInput> inputs;
};

// The script from $SYNET_ORT_BENCH, else bench/ort/ort_bench.mjs next to or
// above the directory holding this executable (a build dir inside the
// repository), else under the current directory. "" if none exists.
std::string find_ort_script();

class OrtProcess {
 public:
  // Spawns the script, which loads the model and runs the warm-up; returns
  // once it reports ready. nullptr and *error otherwise (its own message when
  // it printed one, e.g. onnxruntime-node not installed).
  static std::unique_ptr<OrtProcess> start(const OrtOptions& options, std::string* error);
  ~OrtProcess();  // asks the child to quit and reaps it
  OrtProcess(const OrtProcess&) = delete;
  OrtProcess& operator=(const OrtProcess&) = delete;

  // `count` timed runs in the child; their latencies are appended to *ms.
  bool run_block(int count, std::vector<double>* ms, std::string* error);
  const std::string& version() const { return version_; }

 private:
  OrtProcess() = default;
  bool read_line(std::string* line);

  pid_t pid_ = -1;
  std::FILE* to_child_ = nullptr;
  std::FILE* from_child_ = nullptr;
  std::string version_;
};

}  // namespace synet::cli
