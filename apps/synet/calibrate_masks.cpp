#include "calibrate_masks.h"

#include <opencv2/imgcodecs.hpp>

#include "mask_scoring.h"
#include "traversability_metrics.h"

namespace synet::cli {

Expected<HeldOutMasks> HeldOutMasks::load(const std::string& dir, const std::vector<std::string>& image_paths,
                                          const std::vector<cv::Mat>& images, const app::PreprocessSpec& spec,
                                          const Shape& output_shape) {
  SYNET_ASSIGN_OR_RETURN(app::ScoreMapper mapper, app::ScoreMapper::create(output_shape, {}));
  HeldOutMasks m(spec, std::move(mapper));
  app::Preprocessor pre(spec);
  std::vector<float> scratch(static_cast<size_t>(3) * static_cast<size_t>(spec.width) * static_cast<size_t>(spec.height));
  for (size_t k = 0; k < image_paths.size(); ++k) {
    const std::string path = find_mask(dir, image_paths[k]);
    if (path.empty()) return InvalidArgument("no mask in '" + dir + "' for held-out image '" + image_paths[k] + "'");
    cv::Mat mask = cv::imread(path, cv::IMREAD_GRAYSCALE);
    if (mask.empty()) return InvalidArgument("mask '" + path + "' is not a readable image");
    if (mask.size() != images[k].size())
      return InvalidArgument("mask '" + path + "' is " + std::to_string(mask.cols) + "x" + std::to_string(mask.rows) +
                             " but its image is " + std::to_string(images[k].cols) + "x" +
                             std::to_string(images[k].rows));
    app::FrameMapping map;
    SYNET_RETURN_IF_ERROR(pre.run(images[k], scratch.data(), &map));
    m.masks_.push_back(std::move(mask));
    m.maps_.push_back(map);
  }
  return m;
}

Expected<double> HeldOutMasks::max_f(const std::vector<std::vector<float>>& outputs) {
  if (outputs.size() != masks_.size()) return InvalidArgument("one output per held-out image is needed");
  eval::PixelMetricAccumulator acc;
  cv::Mat scores;
  for (size_t k = 0; k < masks_.size(); ++k) {
    SYNET_RETURN_IF_ERROR(
        full_resolution_scores(spec_, maps_[k], mapper_, outputs[k].data(), masks_[k].size(), &scores));
    acc.add(scores.ptr<float>(), masks_[k].ptr<uint8_t>(), masks_[k].total());
  }
  const eval::PixelMetrics r = acc.compute();
  if (r.positives == 0 || r.negatives == 0)
    return InvalidArgument("the held-out masks need both traversable (1) and non-traversable (0) pixels for MaxF");
  return r.max_f;
}

}  // namespace synet::cli
