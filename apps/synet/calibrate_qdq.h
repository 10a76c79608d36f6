// `synet calibrate --qdq-onnx OUT.onnx`: the calibration just made, written as
// a QDQ ONNX model (calibration/qdq_export.h) that ONNX Runtime runs with the
// same quantization as our INT8 deploy file.
//
// The fused graph we calibrate has no tensor for a Conv's own output when the
// Conv absorbed a residual Add, yet QDQ needs that range (ONNX Runtime fuses
// QLinearConv only when the Conv output goes into a QuantizeLinear, and
// QLinearAdd only with Q/DQ around the Add). So, only when --qdq-onnx is
// asked, the model is imported a second time without fusion and those
// tensors are observed over the same calibration images with the same range
// method: one extra pair of passes, nothing else changes.
#pragma once

#include <map>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "graph.h"
#include "preprocess.h"
#include "range_estimator.h"
#include "synet/status.h"

namespace synet::cli {

struct QdqRequest {
  std::string onnx_path, out_path;
  std::vector<std::string> input_shapes;  // --input NAME:SHAPE
  const Graph* fp32 = nullptr;            // the fused FP32 graph that was calibrated
  const Graph* int8 = nullptr;            // the INT8 graph written to the deploy file
  const std::map<int32_t, calib::QuantParams>* ranges = nullptr;  // by tensor index of *fp32
  std::vector<const cv::Mat*> images;     // the calibration images (not the held-out ones)
  app::PreprocessSpec preprocess;
  calib::RangeMethod method = calib::RangeMethod::kPercentile;
  double percentile = 99.99;
  int threads = 2;
};

// Writes the QDQ model and prints one summary line on stdout.
Status write_calibration_qdq(const QdqRequest& req);

// Writes the ranges of `observed` (tensors of *req.fp32) as a TensorRT
// calibration cache under their ONNX names (req.out_path is unused). A Conv
// the importer split by its Concat (pass_fuse_resize_conv) reads, in the ONNX
// file, a Concat of Resize outputs that our graph does not have: those are
// observed on an unfused import as above, and our graph's own ResizeConv
// outputs, which TensorRT would not know, are left out. Needs the ONNX file
// only then.
Status write_calibration_trt_cache(const QdqRequest& req, const std::vector<int32_t>& observed,
                                   const std::string& path);

}  // namespace synet::cli
