#include "run_config.h"

#include <cmath>
#include <set>

#include <opencv2/core.hpp>

namespace synet::app {

namespace {

template <class T>
void read_num(const cv::FileNode& n, const char* key, T* v) {
  const cv::FileNode k = n[key];
  if (k.empty()) return;
  if constexpr (std::is_same_v<T, bool>) {
    *v = static_cast<int>(k) != 0;
  } else if constexpr (std::is_integral_v<T>) {
    *v = static_cast<T>(static_cast<int>(k));
  } else {
    *v = static_cast<T>(static_cast<double>(k));
  }
}

Status check_keys(const cv::FileNode& n, const char* where, std::set<std::string> known) {
  if (n.empty() || !n.isMap()) return {};
  for (const cv::FileNode& child : n)
    if (!known.count(child.name()))
      return InvalidArgument(std::string("config: unknown key '") + child.name() + "' in " + where);
  return {};
}

constexpr double kDeg = 3.14159265358979323846 / 180.0;

}  // namespace

Expected<RunConfig> load_run_config(const std::string& path) {
  RunConfig c;
  c.source_path = path;
  if (path.empty()) return c;
  cv::FileStorage fs;
  try {
    if (!fs.open(path, cv::FileStorage::READ)) return IoError("cannot read config '" + path + "'");
  } catch (const cv::Exception& e) {
    return InvalidArgument("config '" + path + "' is not valid YAML: " + e.what());
  }
  const cv::FileNode root = fs.root();
  SYNET_RETURN_IF_ERROR(check_keys(root, "the top level",
                                   {"model_id", "heartbeat_hz", "safety", "grid", "camera", "ground_grid", "corridor",
                                    "realtime", "prototype"}));
  read_num(root, "model_id", &c.model_id);
  read_num(root, "heartbeat_hz", &c.heartbeat_hz);
  const cv::FileNode s = root["safety"];
  SYNET_RETURN_IF_ERROR(check_keys(s, "safety", {"frame_budget_ms", "camera_timeout_ms", "healthy_frames"}));
  read_num(s, "frame_budget_ms", &c.safety.frame_budget_ms);
  read_num(s, "camera_timeout_ms", &c.safety.camera_timeout_ms);
  read_num(s, "healthy_frames", &c.safety.healthy_frames);
  const cv::FileNode g = root["grid"];
  SYNET_RETURN_IF_ERROR(check_keys(g, "grid", {"rows", "cols", "score_blocked", "score_free", "min_valid_fraction"}));
  read_num(g, "rows", &c.image_grid.rows);
  read_num(g, "cols", &c.image_grid.cols);
  read_num(g, "score_blocked", &c.image_grid.quant.score_blocked);
  read_num(g, "score_free", &c.image_grid.quant.score_free);
  read_num(g, "min_valid_fraction", &c.image_grid.min_valid_fraction);
  c.ground_grid.quant = c.image_grid.quant;
  const cv::FileNode cam = root["camera"];
  SYNET_RETURN_IF_ERROR(check_keys(cam, "camera", {"fx", "fy", "cx", "cy", "width", "height", "x", "y", "z",
                                                   "yaw_deg", "pitch_deg", "roll_deg"}));
  if (!cam.empty()) {
    c.has_camera = true;
    read_num(cam, "fx", &c.camera.fx);
    read_num(cam, "fy", &c.camera.fy);
    read_num(cam, "cx", &c.camera.cx);
    read_num(cam, "cy", &c.camera.cy);
    read_num(cam, "width", &c.camera.width);
    read_num(cam, "height", &c.camera.height);
    read_num(cam, "x", &c.camera.position.x());
    read_num(cam, "y", &c.camera.position.y());
    read_num(cam, "z", &c.camera.position.z());
    double yaw = 0, pitch = c.camera.pitch / kDeg, roll = 0;
    read_num(cam, "yaw_deg", &yaw);
    read_num(cam, "pitch_deg", &pitch);
    read_num(cam, "roll_deg", &roll);
    c.camera.yaw = yaw * kDeg;
    c.camera.pitch = pitch * kDeg;
    c.camera.roll = roll * kDeg;
  }
  const cv::FileNode gg = root["ground_grid"];
  SYNET_RETURN_IF_ERROR(check_keys(gg, "ground_grid", {"x_min", "x_max", "y_half", "cell_m", "samples"}));
  read_num(gg, "x_min", &c.ground_grid.x_min);
  read_num(gg, "x_max", &c.ground_grid.x_max);
  read_num(gg, "y_half", &c.ground_grid.y_half);
  read_num(gg, "cell_m", &c.ground_grid.cell_m);
  read_num(gg, "samples", &c.ground_grid.samples);
  const cv::FileNode co = root["corridor"];
  SYNET_RETURN_IF_ERROR(check_keys(co, "corridor", {"half_width_m", "stop_distance_m", "blocked_below", "clear_at_least",
                                                    "min_blocked_cells", "clear_frames", "max_invalid_fraction",
                                                    "image_col_lo", "image_col_hi", "image_rows_from_bottom"}));
  read_num(co, "half_width_m", &c.corridor.half_width_m);
  read_num(co, "stop_distance_m", &c.corridor.stop_distance_m);
  read_num(co, "blocked_below", &c.corridor.blocked_below);
  read_num(co, "clear_at_least", &c.corridor.clear_at_least);
  read_num(co, "min_blocked_cells", &c.corridor.min_blocked_cells);
  read_num(co, "clear_frames", &c.corridor.clear_frames);
  read_num(co, "max_invalid_fraction", &c.corridor.max_invalid_fraction);
  read_num(co, "image_col_lo", &c.corridor.image_col_lo);
  read_num(co, "image_col_hi", &c.corridor.image_col_hi);
  read_num(co, "image_rows_from_bottom", &c.corridor.image_rows_from_bottom);
  const cv::FileNode rt = root["realtime"];
  SYNET_RETURN_IF_ERROR(check_keys(rt, "realtime", {"cpu", "priority", "mlockall"}));
  read_num(rt, "cpu", &c.realtime.cpu);
  read_num(rt, "priority", &c.realtime.priority);
  read_num(rt, "mlockall", &c.realtime.mlockall);
  const cv::FileNode proto = root["prototype"];
  if (!proto.empty()) {
    if (!proto.isSeq()) return InvalidArgument("config: 'prototype' must be a list of numbers");
    for (const cv::FileNode& v : proto) c.prototype.push_back(static_cast<float>(static_cast<double>(v)));
  }
  // Ranges that would make the loop meaningless.
  if (!(c.safety.frame_budget_ms > 0)) return InvalidArgument("config: safety.frame_budget_ms must be > 0");
  if (!(c.safety.camera_timeout_ms > 0)) return InvalidArgument("config: safety.camera_timeout_ms must be > 0");
  if (c.safety.healthy_frames < 1) return InvalidArgument("config: safety.healthy_frames must be >= 1");
  if (!(c.heartbeat_hz > 0 && c.heartbeat_hz <= 1000)) return InvalidArgument("config: heartbeat_hz must be in (0, 1000]");
  if (c.image_grid.rows < 1 || c.image_grid.cols < 1 || c.image_grid.rows * c.image_grid.cols > 4096)
    return InvalidArgument("config: grid rows x cols must be between 1 and 4096 cells");
  if (!(c.image_grid.quant.score_free > c.image_grid.quant.score_blocked))
    return InvalidArgument("config: grid.score_free must be greater than grid.score_blocked");
  if (c.has_camera) {
    if (!(c.camera.fx > 0 && c.camera.fy > 0) || c.camera.width < 1 || c.camera.height < 1)
      return InvalidArgument("config: camera fx, fy, width, height must be positive");
    if (!(c.camera.position.z() > 0)) return InvalidArgument("config: camera.z (height above ground) must be > 0");
    if (!(c.ground_grid.x_max > c.ground_grid.x_min && c.ground_grid.cell_m > 0 && c.ground_grid.y_half > 0))
      return InvalidArgument("config: ground_grid needs x_max > x_min, y_half > 0 and cell_m > 0");
    if (c.ground_grid.rows() * c.ground_grid.cols() > 4096)
      return InvalidArgument("config: ground_grid has more than 4096 cells; use a larger cell_m");
  }
  if (c.corridor.clear_at_least < c.corridor.blocked_below)
    return InvalidArgument("config: corridor.clear_at_least must be >= corridor.blocked_below (hysteresis)");
  return c;
}

}  // namespace synet::app
