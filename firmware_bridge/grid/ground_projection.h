// Flat-ground projection: which image pixel sees a point on the ground.
//
// Frames: robot x forward, y left, z up, origin on the ground under the
// robot's reference point; camera optical frame x right, y down, z forward
// (OpenCV's). The camera sits at `position` (metres, robot frame) and is
// turned by yaw (left positive), pitch (down positive), roll; with all three
// zero it looks straight ahead, level.
//
// A ground point (X, Y, 0) maps to the image by the homography
//   H = K [r1 r2 t],  [r1 r2 r3] = R_cam_from_robot,  t = -R_cam_from_robot C,
// (u, v, w) = H (X, Y, 1), pixel (u/w, v/w), in front of the camera iff w > 0.
#pragma once

#include <Eigen/Core>

#include "grid.h"

namespace synet::bridge {

struct CameraModel {
  // Intrinsics for an image of width x height pixels (the camera frame as
  // captured; score maps of another size are scaled to it).
  double fx = 300, fy = 300, cx = 160, cy = 120;
  int width = 320, height = 240;
  Eigen::Vector3d position{0.0, 0.0, 0.5};
  double yaw = 0, pitch = 0.35, roll = 0;  // radians

  Eigen::Matrix3d rotation_robot_from_camera() const;
  Eigen::Matrix3d ground_to_image() const;  // H above
  // Ground point -> pixel; false when the point is behind the camera.
  bool project(double x, double y, double* u, double* v) const;
  // Pixel -> ground point; false when that ray never meets the ground ahead.
  bool back_project(double u, double v, double* x, double* y) const;
};

// Ground cells: rows along x (row 0 farthest, at x_max), cols along y (col 0
// leftmost, at +y_half), each `cell_m` square.
struct GroundGridConfig {
  double x_min = 0.3, x_max = 4.3;  // metres ahead
  double y_half = 1.6;              // metres to each side
  double cell_m = 0.25;
  int samples = 3;                  // samples x samples points per cell
  float min_valid_fraction = 0.5f;  // of samples inside the image with a score
  CellQuantizer quant;
  int rows() const;
  int cols() const;
  double cell_center_x(int row) const;
  double cell_center_y(int col) const;
};

// Per-cell sample positions in score-map pixels, computed once for a camera,
// a grid and a score-map size; fill() then only reads the map (bilinear).
class GroundGridSampler {
 public:
  GroundGridSampler(const CameraModel& cam, const GroundGridConfig& cfg, int map_rows, int map_cols);
  int map_rows() const { return map_rows_; }
  int map_cols() const { return map_cols_; }
  // out is resized to cfg.rows() x cfg.cols(); no allocation once it is.
  void fill(const ScoreMapView& map, Grid* out) const;

 private:
  GroundGridConfig cfg_;
  int map_rows_, map_cols_;
  std::vector<float> sample_u_, sample_v_;  // per cell x sample; NaN = not visible
};

}  // namespace synet::bridge
