#include "overlay.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <opencv2/highgui.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace synet::app {

namespace {

// Traversability colour: red (blocked) .. yellow .. green (free), BGR.
cv::Scalar cell_colour(uint8_t v) {
  const double t = v / static_cast<double>(bridge::kCellMax);
  return t < 0.5 ? cv::Scalar(0, 255 * (2 * t), 255) : cv::Scalar(0, 255, 255 * (2 - 2 * t));
}

void draw_image_grid(const bridge::Grid& g, const bridge::CorridorMask* corridor, cv::Mat& img) {
  const double cw = static_cast<double>(img.cols) / g.cols, ch = static_cast<double>(img.rows) / g.rows;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const cv::Rect cell(static_cast<int>(c * cw), static_cast<int>(r * ch), static_cast<int>(cw), static_cast<int>(ch));
      const bool in = corridor != nullptr && corridor->inside[static_cast<size_t>(r * g.cols + c)] != 0;
      if (!g.is_valid(r, c)) {
        cv::line(img, cell.tl(), cell.br(), cv::Scalar(128, 128, 128), 1);
      } else if (g.at(r, c) < bridge::kCellMax / 2) {
        cv::rectangle(img, cell, cell_colour(g.at(r, c)), in ? 2 : 1);
      }
      if (in) cv::rectangle(img, cell, cv::Scalar(255, 255, 255), 1);
    }
}

// The ground grid seen from above: rows = distance (far at the top), in a
// corner inset.
void draw_ground_inset(const bridge::Grid& g, const bridge::CorridorMask* corridor, cv::Mat& img) {
  const int cell = std::max(4, std::min(img.rows / 2 / std::max(1, g.rows), img.cols / 3 / std::max(1, g.cols)));
  const cv::Rect area(img.cols - g.cols * cell - 6, 6, g.cols * cell, g.rows * cell);
  if (area.x < 0) return;
  img(area).setTo(cv::Scalar(30, 30, 30));
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      const cv::Rect rc(area.x + c * cell, area.y + r * cell, cell - 1, cell - 1);
      if (g.is_valid(r, c)) cv::rectangle(img, rc, cell_colour(g.at(r, c)), cv::FILLED);
      if (corridor != nullptr && corridor->inside[static_cast<size_t>(r * g.cols + c)])
        cv::rectangle(img, rc, cv::Scalar(255, 255, 255), 1);
    }
  cv::rectangle(img, area, cv::Scalar(200, 200, 200), 1);
}

}  // namespace

void draw_overlay(const OverlayInput& in, cv::Mat* out) {
  const cv::Mat& frame = *in.frame;
  // Heat map at frame size, blended 40 %.
  cv::Mat s(in.scores.rows, in.scores.cols, CV_32F, const_cast<float*>(in.scores.data));
  cv::Mat norm, u8, heat, big;
  s.convertTo(norm, CV_32F, 1.0 / (in.score_hi - in.score_lo), -in.score_lo / (in.score_hi - in.score_lo));
  // Reversed so that, as for the grid cells, red means blocked and blue free.
  norm.convertTo(u8, CV_8U, -255.0, 255.0);
  cv::applyColorMap(u8, heat, cv::COLORMAP_JET);
  cv::resize(heat, big, frame.size(), 0, 0, cv::INTER_LINEAR);
  cv::addWeighted(frame, 0.6, big, 0.4, 0.0, *out);
  if (in.grid != nullptr) {
    if (in.ground_grid)
      draw_ground_inset(*in.grid, in.corridor, *out);
    else
      draw_image_grid(*in.grid, in.corridor, *out);
  }
  // State banner.
  char text[160];
  std::snprintf(text, sizeof text, "%s  %s  faults 0x%02x  %.1f ms  #%llu", in.stop ? "STOP" : "GO", in.reason, in.faults,
                in.latency_ms, static_cast<unsigned long long>(in.frame_index));
  const cv::Scalar colour = in.stop ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 200, 0);
  const double font = std::clamp(out->cols / 700.0, 0.3, 0.8);
  const int bar = static_cast<int>(std::lround(30 * font + 6));
  cv::rectangle(*out, cv::Rect(0, 0, out->cols, bar), cv::Scalar(0, 0, 0), cv::FILLED);
  cv::putText(*out, text, cv::Point(4, bar - 6), cv::FONT_HERSHEY_SIMPLEX, font, colour, 1, cv::LINE_AA);
  if (in.stop) cv::rectangle(*out, cv::Rect(0, 0, out->cols, out->rows), colour, 4);
}

bool write_image(const std::string& path, const cv::Mat& img) { return cv::imwrite(path, img); }

void show_image(const char* window, const cv::Mat& img) {
  cv::imshow(window, img);
  cv::waitKey(1);
}

}  // namespace synet::app
