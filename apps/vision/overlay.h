// Pictures of what the pipeline sees: the score map as a heat overlay on
// the camera frame, the grid (image cells, or the ground grid drawn as a
// bird's-eye inset), the corridor and the STOP state. For
// `synet run --save-overlay DIR` and `--show`.
#pragma once

#include <string>

#include <opencv2/core.hpp>

#include "ground_projection.h"
#include "grid.h"
#include "preprocess.h"
#include "stop_decision.h"

namespace synet::app {

struct OverlayInput {
  const cv::Mat* frame = nullptr;      // BGR, as captured
  bridge::ScoreMapView scores;         // model output resolution
  const bridge::Grid* grid = nullptr;  // may be null
  const bridge::CorridorMask* corridor = nullptr;
  bool ground_grid = false;            // grid is the ground grid (drawn as an inset)
  bool stop = false;
  const char* reason = "";
  uint16_t faults = 0;
  double latency_ms = 0;
  uint64_t frame_index = 0;
  float score_lo = -1.f, score_hi = 1.f;  // colour range of the heat map
};

// Draws into *out (allocated on first use, reused afterwards).
void draw_overlay(const OverlayInput& in, cv::Mat* out);

// cv::imwrite / cv::imshow + waitKey(1), kept here so the CLI needs no
// OpenCV headers beyond core.
bool write_image(const std::string& path, const cv::Mat& img);
void show_image(const char* window, const cv::Mat& img);

}  // namespace synet::app
