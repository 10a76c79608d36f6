#include "mask_scoring.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include <opencv2/imgproc.hpp>

namespace synet::cli {

namespace fs = std::filesystem;

std::string find_mask(const std::string& dir, const std::string& image_path) {
  const fs::path image(image_path);
  for (const char* ext : {".png", ".bmp", ".tif", ".tiff", ".pgm"}) {
    const fs::path p = fs::path(dir) / (image.stem().string() + ext);
    if (fs::exists(p)) return p.string();
  }
  return {};
}

Status full_resolution_scores(const app::PreprocessSpec& spec, const app::FrameMapping& map, app::ScoreMapper& mapper,
                              const float* output, cv::Size image_size, cv::Mat* scores) {
  if (image_size.width <= 0 || image_size.height <= 0) return InvalidArgument("empty image size");
  mapper.compute(output);  // NaN / Inf stay in the map: the metrics ignore NaN scores
  cv::Mat small(mapper.rows(), mapper.cols(), CV_32F, const_cast<float*>(mapper.map()));
  if (spec.letterbox) {
    // Crop the part of the map that covers the image, then stretch it.
    const double fx = static_cast<double>(mapper.cols()) / spec.width;
    const double fy = static_cast<double>(mapper.rows()) / spec.height;
    const int x0 = static_cast<int>(std::lround(-map.ox / map.sx * fx)), y0 = static_cast<int>(std::lround(-map.oy / map.sy * fy));
    const int w = std::max(1, mapper.cols() - 2 * x0), h = std::max(1, mapper.rows() - 2 * y0);
    small = small(cv::Rect(std::max(0, x0), std::max(0, y0), std::min(w, mapper.cols()), std::min(h, mapper.rows())));
  }
  cv::resize(small, *scores, image_size, 0, 0, cv::INTER_LINEAR);
  return {};
}

}  // namespace synet::cli
