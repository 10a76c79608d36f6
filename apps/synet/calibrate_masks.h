// `synet calibrate --masks DIR --max-maxf-drop D`: the held-out images'
// ground-truth masks (the format `synet eval` reads: 1 traversable,
// 0 not, 255 ignore; same stem as the image), and the MaxF of a model's
// outputs against them, scored the way `synet eval` scores (the score map
// upsampled to the mask's resolution).
#pragma once

#include <utility>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "preprocess.h"
#include "score_map.h"
#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet::cli {

class HeldOutMasks {
 public:
  // One mask per held-out image (same order). An image without a readable
  // mask of its own size is an error: the MaxF would silently cover fewer
  // images than the report says.
  static Expected<HeldOutMasks> load(const std::string& dir, const std::vector<std::string>& image_paths,
                                     const std::vector<cv::Mat>& images, const app::PreprocessSpec& spec,
                                     const Shape& output_shape);

  // MaxF over the held-out images of `outputs[k]`, the model output for image k.
  Expected<double> max_f(const std::vector<std::vector<float>>& outputs);

  size_t size() const { return masks_.size(); }

 private:
  HeldOutMasks(app::PreprocessSpec spec, app::ScoreMapper mapper) : spec_(std::move(spec)), mapper_(std::move(mapper)) {}
  app::PreprocessSpec spec_;
  app::ScoreMapper mapper_;
  std::vector<cv::Mat> masks_;
  std::vector<app::FrameMapping> maps_;  // what preprocessing did to each image
};

}  // namespace synet::cli
