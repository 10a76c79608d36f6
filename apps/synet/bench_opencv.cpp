#include "bench_opencv.h"

#ifdef SYNET_HAVE_OPENCV
#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/dnn.hpp>
#endif

namespace synet::cli {

#ifdef SYNET_HAVE_OPENCV

namespace {

// cv::Exception::what() spans several lines (file, function, message); one line reads better in a table.
std::string one_line(const cv::Exception& e) {
  std::string s = e.what();
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

class OpenCvRunnerImpl final : public OpenCvRunner {
 public:
  cv::dnn::Net net;
  std::vector<std::string> input_names;
  std::vector<cv::Mat> blobs;
  std::vector<std::string> output_names;
  std::vector<cv::Mat> outputs;

  bool run(std::string* error) override {
    try {
      for (size_t i = 0; i < blobs.size(); ++i) net.setInput(blobs[i], input_names[i]);
      net.forward(outputs, output_names);
      return true;
    } catch (const cv::Exception& e) {
      *error = "forward failed: " + one_line(e);
      return false;
    }
  }
};

}  // namespace

std::string OpenCvRunner::version() { return CV_VERSION; }

std::unique_ptr<OpenCvRunner> OpenCvRunner::create(const std::string& onnx_path, int threads,
                                                   const std::vector<InputData>& inputs, std::string* error) {
  auto r = std::make_unique<OpenCvRunnerImpl>();
  try {
    // OpenCV's importer logs every unsupported node at INFO/WARNING; the failure message says enough.
    cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_ERROR);
    cv::setNumThreads(threads);
    r->net = cv::dnn::readNetFromONNX(onnx_path);
    if (r->net.empty()) {
      *error = "failed to import: empty network";
      return nullptr;
    }
    r->net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    r->net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    for (const auto& in : inputs) {
      if (in.view.dtype != DType::kFloat32) {
        *error = "failed to import: input '" + in.name + "' is " + dtype_name(in.view.dtype) +
                 "; this comparison feeds float32 only";
        return nullptr;
      }
      std::vector<int> dims;
      for (int d = 0; d < in.view.shape.rank; ++d) dims.push_back(static_cast<int>(in.view.shape[d]));
      if (dims.empty()) dims.push_back(1);
      cv::Mat wrapped(static_cast<int>(dims.size()), dims.data(), CV_32F, in.view.ptr);
      r->input_names.push_back(in.name);
      r->blobs.push_back(wrapped.clone());
    }
    for (const auto& name : r->net.getUnconnectedOutLayersNames()) r->output_names.push_back(name);
  } catch (const cv::Exception& e) {
    *error = "failed to import: " + one_line(e);
    return nullptr;
  }
  return r;
}

#else

std::string OpenCvRunner::version() { return ""; }

std::unique_ptr<OpenCvRunner> OpenCvRunner::create(const std::string&, int, const std::vector<InputData>&,
                                                   std::string* error) {
  *error = "not available: this synet was built without OpenCV (SYNET_WITH_OPENCV=OFF or OpenCV not found)";
  return nullptr;
}

#endif

}  // namespace synet::cli
