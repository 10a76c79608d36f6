#include "ground_projection.h"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

namespace synet::bridge {

namespace {

// Bilinear sample of map at (u, v) in pixel units (pixel centres at
// integers); NaN outside the map or when a neighbour has no score.
float bilinear(const ScoreMapView& m, float u, float v) {
  if (!(u >= 0.f && v >= 0.f && u <= static_cast<float>(m.cols - 1) && v <= static_cast<float>(m.rows - 1)))
    return std::numeric_limits<float>::quiet_NaN();
  const int x0 = static_cast<int>(u), y0 = static_cast<int>(v);
  const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
  const float fx = u - static_cast<float>(x0), fy = v - static_cast<float>(y0);
  auto at = [&](int y, int x) { return m.data[static_cast<size_t>(y) * static_cast<size_t>(m.cols) + static_cast<size_t>(x)]; };
  const float top = at(y0, x0) * (1 - fx) + at(y0, x1) * fx;
  const float bot = at(y1, x0) * (1 - fx) + at(y1, x1) * fx;
  return top * (1 - fy) + bot * fy;
}

}  // namespace

Eigen::Matrix3d CameraModel::rotation_robot_from_camera() const {
  // Camera axes in robot coordinates for a level, forward-looking camera:
  // x_cam = -y_robot, y_cam = -z_robot, z_cam = +x_robot.
  Eigen::Matrix3d base;
  base << 0, 0, 1, -1, 0, 0, 0, -1, 0;
  const Eigen::Matrix3d turn = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                                Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                                Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                   .toRotationMatrix();
  return turn * base;
}

Eigen::Matrix3d CameraModel::ground_to_image() const {
  const Eigen::Matrix3d r = rotation_robot_from_camera().transpose();  // cam from robot
  const Eigen::Vector3d t = -r * position;
  Eigen::Matrix3d rt;
  rt.col(0) = r.col(0);
  rt.col(1) = r.col(1);
  rt.col(2) = t;
  Eigen::Matrix3d k;
  k << fx, 0, cx, 0, fy, cy, 0, 0, 1;
  return k * rt;
}

bool CameraModel::project(double x, double y, double* u, double* v) const {
  const Eigen::Vector3d p = ground_to_image() * Eigen::Vector3d(x, y, 1.0);
  if (!(p.z() > 1e-9)) return false;
  *u = p.x() / p.z();
  *v = p.y() / p.z();
  return true;
}

bool CameraModel::back_project(double u, double v, double* x, double* y) const {
  // Ray through the pixel, in robot coordinates, intersected with z = 0.
  const Eigen::Vector3d ray_cam((u - cx) / fx, (v - cy) / fy, 1.0);
  const Eigen::Vector3d ray = rotation_robot_from_camera() * ray_cam;
  if (!(ray.z() < -1e-12)) return false;  // parallel to or away from the ground
  const double s = -position.z() / ray.z();
  *x = position.x() + s * ray.x();
  *y = position.y() + s * ray.y();
  return true;
}

int GroundGridConfig::rows() const { return std::max(1, static_cast<int>(std::lround((x_max - x_min) / cell_m))); }
int GroundGridConfig::cols() const { return std::max(1, static_cast<int>(std::lround(2 * y_half / cell_m))); }
double GroundGridConfig::cell_center_x(int row) const { return x_max - (row + 0.5) * cell_m; }
double GroundGridConfig::cell_center_y(int col) const { return y_half - (col + 0.5) * cell_m; }

GroundGridSampler::GroundGridSampler(const CameraModel& cam, const GroundGridConfig& cfg, int map_rows, int map_cols)
    : cfg_(cfg), map_rows_(map_rows), map_cols_(map_cols) {
  const int rows = cfg.rows(), cols = cfg.cols(), s = std::max(1, cfg.samples);
  const size_t n = static_cast<size_t>(rows * cols * s * s);
  sample_u_.assign(n, std::numeric_limits<float>::quiet_NaN());
  sample_v_.assign(n, std::numeric_limits<float>::quiet_NaN());
  // Camera pixel -> map pixel, both with pixel centres at integers.
  const double su = static_cast<double>(map_cols) / cam.width, sv = static_cast<double>(map_rows) / cam.height;
  size_t i = 0;
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c)
      for (int a = 0; a < s; ++a)
        for (int b = 0; b < s; ++b, ++i) {
          const double x = cfg.cell_center_x(r) + ((a + 0.5) / s - 0.5) * cfg.cell_m;
          const double y = cfg.cell_center_y(c) + ((b + 0.5) / s - 0.5) * cfg.cell_m;
          double u, v;
          if (!cam.project(x, y, &u, &v)) continue;
          sample_u_[i] = static_cast<float>((u + 0.5) * su - 0.5);
          sample_v_[i] = static_cast<float>((v + 0.5) * sv - 0.5);
        }
}

void GroundGridSampler::fill(const ScoreMapView& map, Grid* out) const {
  const int rows = cfg_.rows(), cols = cfg_.cols(), s = std::max(1, cfg_.samples), per = s * s;
  out->resize(rows, cols);
  if (map.rows != map_rows_ || map.cols != map_cols_ || map.data == nullptr) {
    // Sampled for another map size: nothing here can be trusted.
    std::fill(out->valid.begin(), out->valid.end(), uint8_t{0});
    std::fill(out->value.begin(), out->value.end(), uint8_t{0});
    return;
  }
  const int need = std::max(1, static_cast<int>(std::ceil(cfg_.min_valid_fraction * per)));
  for (int cell = 0; cell < rows * cols; ++cell) {
    double sum = 0;
    int n = 0;
    for (int k = 0; k < per; ++k) {
      const size_t i = static_cast<size_t>(cell * per + k);
      if (std::isnan(sample_u_[i])) continue;
      const float v = bilinear(map, sample_u_[i], sample_v_[i]);
      if (std::isfinite(v)) {
        sum += v;
        ++n;
      }
    }
    const bool ok = n >= need;
    out->valid[static_cast<size_t>(cell)] = ok ? 1 : 0;
    out->value[static_cast<size_t>(cell)] = ok ? cfg_.quant.quantize(static_cast<float>(sum / n)) : 0;
  }
}

}  // namespace synet::bridge
