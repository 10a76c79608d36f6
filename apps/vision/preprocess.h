// Camera frame (8-bit BGR, any size) -> the model's float NCHW input, as a
// PreprocessSpec says. Buffers are kept between frames, so a steady stream
// of same-sized frames allocates nothing after the first.
#pragma once

#include <opencv2/core.hpp>

#include "preprocess_spec.h"

namespace synet::app {

// Where the model's input sits inside the frame, for drawing results back
// onto it: model pixel (x, y) covers frame pixel (x*sx + ox, y*sy + oy).
struct FrameMapping {
  double sx = 1, sy = 1, ox = 0, oy = 0;
};

class Preprocessor {
 public:
  explicit Preprocessor(const PreprocessSpec& spec) : spec_(spec) {}
  // Writes 3 x height x width floats to out. Errors for an empty frame or
  // one that is not 8-bit with 1, 3 or 4 channels.
  Status run(const cv::Mat& frame, float* out, FrameMapping* mapping = nullptr);
  const PreprocessSpec& spec() const { return spec_; }

 private:
  PreprocessSpec spec_;
  cv::Mat bgr_, resized_, canvas_;
};

}  // namespace synet::app
