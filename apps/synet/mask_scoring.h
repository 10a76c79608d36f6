// What `synet eval` and `synet calibrate --max-maxf-drop` share to score a
// model against ground-truth masks: finding an image's mask, and turning a
// model output into a score map at the image's resolution (the masks').
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "preprocess.h"
#include "score_map.h"
#include "synet/status.h"

namespace synet::cli {

// The mask for an image: same stem, any of the usual extensions; "" if none.
std::string find_mask(const std::string& dir, const std::string& image_path);

// The mapper's score map of `output`, cropped to the part that covers the
// image when the preprocessing letterboxed it (`map`: what Preprocessor::run
// reported), then upsampled bilinearly to `image_size`.
Status full_resolution_scores(const app::PreprocessSpec& spec, const app::FrameMapping& map, app::ScoreMapper& mapper,
                              const float* output, cv::Size image_size, cv::Mat* scores);

}  // namespace synet::cli
