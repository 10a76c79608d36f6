// robot.yaml for `synet run`: camera geometry, grid, corridor, deadlines and
// real-time options. Read with OpenCV's FileStorage (YAML), every key
// optional with the defaults below; unknown top-level keys are an error so
// a typo does not silently fall back to a default.
#pragma once

#include <string>
#include <vector>

#include "ground_projection.h"
#include "grid.h"
#include "safety_monitor.h"
#include "stop_decision.h"
#include "synet/status.h"

namespace synet::app {

struct RealtimeConfig {
  int cpu = -1;          // pin the inference thread to this CPU (-1: no)
  int priority = 0;      // SCHED_FIFO priority 1..99 (0: normal scheduling)
  bool mlockall = false; // lock all pages (no page faults in the loop)
};

struct RunConfig {
  int model_id = 1;          // reported in the heartbeat
  double heartbeat_hz = 20;
  bridge::SafetyConfig safety;
  bridge::ImageGridConfig image_grid;
  bool has_camera = false;   // a `camera:` block selects the ground grid and its corridor
  bridge::CameraModel camera;
  bridge::GroundGridConfig ground_grid;
  bridge::CorridorConfig corridor;
  RealtimeConfig realtime;
  std::vector<float> prototype;  // optional: model outputs features; score = cosine to this
  std::string source_path;       // the file it came from ("" = defaults)
};

Expected<RunConfig> load_run_config(const std::string& path);

}  // namespace synet::app
