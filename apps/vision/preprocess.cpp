#include "preprocess.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <opencv2/imgproc.hpp>

namespace synet::app {

Status Preprocessor::run(const cv::Mat& frame, float* out, FrameMapping* mapping) {
  if (frame.empty()) return InvalidArgument("empty frame");
  if (frame.depth() != CV_8U || (frame.channels() != 1 && frame.channels() != 3 && frame.channels() != 4))
    return InvalidArgument("frame type " + std::to_string(frame.type()) +
                           " not supported: need 8-bit gray, BGR or BGRA");
  const cv::Mat* src = &frame;
  if (frame.channels() == 1) {
    cv::cvtColor(frame, bgr_, cv::COLOR_GRAY2BGR);
    src = &bgr_;
  } else if (frame.channels() == 4) {
    cv::cvtColor(frame, bgr_, cv::COLOR_BGRA2BGR);
    src = &bgr_;
  }
  const int w = spec_.width, h = spec_.height;
  FrameMapping map;
  const cv::Mat* img;
  // INTER_AREA when shrinking (no aliasing), bilinear when enlarging.
  auto interp = [&](int dst_w) { return dst_w < src->cols ? cv::INTER_AREA : cv::INTER_LINEAR; };
  if (!spec_.letterbox) {
    cv::resize(*src, resized_, cv::Size(w, h), 0, 0, interp(w));
    map.sx = static_cast<double>(src->cols) / w;
    map.sy = static_cast<double>(src->rows) / h;
    img = &resized_;
  } else {
    const double s = std::min(static_cast<double>(w) / src->cols, static_cast<double>(h) / src->rows);
    const int rw = std::max(1, static_cast<int>(std::lround(src->cols * s)));
    const int rh = std::max(1, static_cast<int>(std::lround(src->rows * s)));
    cv::resize(*src, resized_, cv::Size(rw, rh), 0, 0, interp(rw));
    const int ox = (w - rw) / 2, oy = (h - rh) / 2;
    canvas_.create(h, w, CV_8UC3);
    canvas_.setTo(cv::Scalar::all(0));
    resized_.copyTo(canvas_(cv::Rect(ox, oy, rw, rh)));
    map.sx = map.sy = 1.0 / s;
    map.ox = -ox / s;
    map.oy = -oy / s;
    img = &canvas_;
  }
  // Per channel c of the output: value = (pixel * scale - mean) / std.
  const size_t plane = static_cast<size_t>(w) * static_cast<size_t>(h);
  float a[3], b[3];
  for (int c = 0; c < 3; ++c) {
    a[c] = spec_.scale / spec_.stddev[static_cast<size_t>(c)];
    b[c] = -spec_.mean[static_cast<size_t>(c)] / spec_.stddev[static_cast<size_t>(c)];
  }
  const int x0 = spec_.letterbox ? static_cast<int>(std::lround(-map.ox / map.sx)) : 0;
  const int y0 = spec_.letterbox ? static_cast<int>(std::lround(-map.oy / map.sy)) : 0;
  const int x1 = spec_.letterbox ? x0 + resized_.cols : w, y1 = spec_.letterbox ? y0 + resized_.rows : h;
  for (int y = 0; y < h; ++y) {
    const uint8_t* row = img->ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const bool pad = y < y0 || y >= y1 || x < x0 || x >= x1;
      for (int c = 0; c < 3; ++c) {
        // Frames are BGR: the model's channel c is BGR index 2-c for RGB.
        const int src_c = spec_.rgb ? 2 - c : c;
        out[static_cast<size_t>(c) * plane + static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x)] =
            pad ? spec_.pad_value : row[x * 3 + src_c] * a[c] + b[c];
      }
    }
  }
  if (mapping != nullptr) *mapping = map;
  return {};
}

}  // namespace synet::app
