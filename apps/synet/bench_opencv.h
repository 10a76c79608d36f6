// OpenCV DNN as a comparison point for `synet bench --compare`, in process.
// Optional at build time: without SYNET_HAVE_OPENCV, create() reports that
// this `synet` was built without OpenCV. Only the CLI links OpenCV; the
// runtime library never does.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "synet/synet.h"

namespace synet::cli {

struct InputData {
  std::string name;
  TensorView view;  // borrowed; copied by create()
};

class OpenCvRunner {
 public:
  // readNetFromONNX, DNN_BACKEND_OPENCV / DNN_TARGET_CPU, cv::setNumThreads(threads).
  // nullptr and *error ("failed to import: ...", "built without OpenCV") on failure.
  static std::unique_ptr<OpenCvRunner> create(const std::string& onnx_path, int threads,
                                              const std::vector<InputData>& inputs, std::string* error);
  static std::string version();  // "4.6.0", or "" when built without OpenCV

  virtual ~OpenCvRunner() = default;
  // One setInput + forward of every output; false and *error if OpenCV throws.
  virtual bool run(std::string* error) = 0;
};

}  // namespace synet::cli
