// Image grid, ground projection (homography, sampler) and the corridor STOP
// logic with its hysteresis.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include <Eigen/LU>
#include <vector>

#include "grid.h"
#include "ground_projection.h"
#include "stop_decision.h"

namespace synet::bridge {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

TEST(CellQuantizer, EndsMonotonicAndNaN) {
  CellQuantizer q;
  q.score_blocked = 0.2f;
  q.score_free = 0.8f;
  EXPECT_EQ(q.quantize(-1.f), 0);
  EXPECT_EQ(q.quantize(0.2f), 0);
  EXPECT_EQ(q.quantize(0.8f), kCellMax);
  EXPECT_EQ(q.quantize(5.f), kCellMax);
  EXPECT_EQ(q.quantize(kNaN), 0);
  EXPECT_EQ(q.quantize(0.5f), 8);  // halfway: 7.5 rounds to 8
  uint8_t prev = 0;
  for (float s = 0.f; s <= 1.f; s += 0.01f) {
    const uint8_t v = q.quantize(s);
    EXPECT_GE(v, prev);
    prev = v;
    EXPECT_NEAR(q.dequantize(v), std::clamp(s, 0.2f, 0.8f), 0.6f / 15 / 2 + 1e-6f);
  }
}

TEST(ImageGrid, AveragesCellsAndMarksMissingScores) {
  const int rows = 30, cols = 40;
  std::vector<float> map(rows * cols, 1.f);
  // An obstacle in the bottom-middle cells of a 3x4 grid (cell = 10x10 px).
  for (int y = 20; y < 30; ++y)
    for (int x = 10; x < 20; ++x) map[y * cols + x] = 0.f;
  // No score over most of the top-left cell.
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 10; ++x) map[y * cols + x] = kNaN;
  ImageGridConfig cfg;
  cfg.rows = 3;
  cfg.cols = 4;
  Grid g;
  make_image_grid({map.data(), rows, cols}, cfg, &g);
  ASSERT_EQ(g.rows, 3);
  ASSERT_EQ(g.cols, 4);
  EXPECT_FALSE(g.is_valid(0, 0));
  EXPECT_TRUE(g.is_valid(0, 1));
  EXPECT_EQ(g.at(2, 1), 0);
  EXPECT_EQ(g.at(2, 2), kCellMax);
  EXPECT_EQ(g.at(1, 1), kCellMax);
}

TEST(ImageGrid, MoreCellsThanPixels) {
  std::vector<float> map = {0.f, 1.f, 1.f, 0.f};
  ImageGridConfig cfg;
  cfg.rows = 4;
  cfg.cols = 4;
  Grid g;
  make_image_grid({map.data(), 2, 2}, cfg, &g);
  EXPECT_EQ(g.at(0, 0), 0);
  EXPECT_EQ(g.at(0, 3), kCellMax);
  EXPECT_EQ(g.at(3, 3), 0);
  for (uint8_t v : g.valid) EXPECT_EQ(v, 1);
}

CameraModel test_camera() {
  CameraModel cam;
  cam.fx = cam.fy = 320;
  cam.cx = 160;
  cam.cy = 120;
  cam.width = 320;
  cam.height = 240;
  cam.position = {0.2, 0.05, 0.6};
  cam.pitch = 0.4;
  cam.yaw = 0.05;
  cam.roll = -0.02;
  return cam;
}

TEST(GroundProjection, PrincipalRayHitsGroundAtHeightOverTanPitch) {
  CameraModel cam;
  cam.position = {0, 0, 0.5};
  cam.pitch = 0.3;
  double u, v;
  ASSERT_TRUE(cam.project(0.5 / std::tan(0.3), 0.0, &u, &v));
  EXPECT_NEAR(u, cam.cx, 1e-9);
  EXPECT_NEAR(v, cam.cy, 1e-9);
  // Left of the robot is left in the image; farther is higher up.
  double ul, vl, uf, vf;
  ASSERT_TRUE(cam.project(1.5, 0.5, &ul, &vl));
  ASSERT_TRUE(cam.project(3.0, 0.0, &uf, &vf));
  EXPECT_LT(ul, cam.cx);
  EXPECT_LT(vf, cam.cy);
  EXPECT_FALSE(cam.project(-2.0, 0.0, &u, &v));  // behind the camera
}

TEST(GroundProjection, HomographyAndBackProjectionRoundTrip) {
  const CameraModel cam = test_camera();
  const Eigen::Matrix3d r = cam.rotation_robot_from_camera();
  EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0, 1e-12);
  EXPECT_NEAR(r.determinant(), 1, 1e-12);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> dx(0.8, 8.0), dy(-2.0, 2.0);
  for (int i = 0; i < 200; ++i) {
    const double x = dx(rng), y = dy(rng);
    // Independent of H: transform the 3-D point and apply the pinhole.
    const Eigen::Vector3d pc = r.transpose() * (Eigen::Vector3d(x, y, 0) - cam.position);
    double u, v;
    ASSERT_TRUE(cam.project(x, y, &u, &v));
    EXPECT_NEAR(u, cam.fx * pc.x() / pc.z() + cam.cx, 1e-6);
    EXPECT_NEAR(v, cam.fy * pc.y() / pc.z() + cam.cy, 1e-6);
    double bx, by;
    ASSERT_TRUE(cam.back_project(u, v, &bx, &by));
    EXPECT_NEAR(bx, x, 1e-6);
    EXPECT_NEAR(by, y, 1e-6);
  }
  double x, y;
  // A pixel above the horizon never meets the ground.
  EXPECT_FALSE(cam.back_project(cam.cx, cam.cy - cam.fy * std::tan(cam.pitch) - 50, &x, &y));
}

TEST(GroundGrid, ObstacleOnTheGroundLandsInItsCells) {
  const CameraModel cam = test_camera();
  GroundGridConfig gc;
  gc.x_min = 0.8;
  gc.x_max = 4.8;
  gc.y_half = 1.5;
  gc.cell_m = 0.25;
  // A score map at a quarter of the camera resolution, made by casting each
  // map pixel's ray: obstacle rectangle x in [2.0, 2.5], y in [-0.25, 0.25].
  const int mr = 60, mc = 80;
  std::vector<float> map(mr * mc);
  for (int v = 0; v < mr; ++v)
    for (int u = 0; u < mc; ++u) {
      double x, y;
      const bool hit = cam.back_project((u + 0.5) * 4 - 0.5, (v + 0.5) * 4 - 0.5, &x, &y);
      map[v * mc + u] = !hit ? kNaN : (x >= 2.0 && x <= 2.5 && y >= -0.25 && y <= 0.25 ? 0.f : 1.f);
    }
  GroundGridSampler sampler(cam, gc, mr, mc);
  Grid g;
  sampler.fill({map.data(), mr, mc}, &g);
  ASSERT_EQ(g.rows, 16);
  ASSERT_EQ(g.cols, 12);
  int blocked = 0;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) {
      if (!g.is_valid(r, c) || g.at(r, c) > 7) continue;
      ++blocked;
      EXPECT_GE(gc.cell_center_x(r), 1.8) << r << "," << c;
      EXPECT_LE(gc.cell_center_x(r), 2.7) << r << "," << c;
      EXPECT_LE(std::fabs(gc.cell_center_y(c)), 0.45) << r << "," << c;
    }
  EXPECT_GE(blocked, 4);  // the 2x2 cells fully inside
  // A map of the wrong size is refused cell by cell, not misread.
  Grid bad;
  sampler.fill({map.data(), mr - 1, mc}, &bad);
  for (uint8_t v : bad.valid) EXPECT_EQ(v, 0);
}

TEST(Corridor, GroundMaskFollowsWidthAndDistance) {
  GroundGridConfig gc;  // x 0.3..4.3, y +-1.6, 0.25 m
  CorridorConfig cc;
  cc.half_width_m = 0.4;
  cc.stop_distance_m = 1.0;
  const CorridorMask m = ground_corridor(gc, cc);
  ASSERT_EQ(m.rows, 16);
  ASSERT_EQ(m.cols, 13);  // lround(3.2 / 0.25)
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) {
      const bool in = m.inside[static_cast<size_t>(r * m.cols + c)] != 0;
      const bool near = gc.cell_center_x(r) - 0.125 <= 0.3 + 1.0;
      const bool wide = std::fabs(gc.cell_center_y(c)) - 0.125 < 0.4;
      EXPECT_EQ(in, near && wide) << r << "," << c;
    }
  EXPECT_GT(m.count(), 0);
}

Grid uniform(int rows, int cols, uint8_t v) {
  Grid g;
  g.resize(rows, cols);
  std::fill(g.value.begin(), g.value.end(), v);
  std::fill(g.valid.begin(), g.valid.end(), uint8_t{1});
  return g;
}

TEST(StopLogic, HysteresisOnThresholdAndTime) {
  CorridorConfig cc;
  cc.blocked_below = 6;
  cc.clear_at_least = 9;
  cc.clear_frames = 3;
  const CorridorMask mask = image_corridor(4, 4, cc);
  ASSERT_GT(mask.count(), 0);
  StopLogic logic(cc);
  EXPECT_FALSE(logic.update(uniform(4, 4, 15), mask).stop);
  // An obstacle stops at once.
  Grid g = uniform(4, 4, 15);
  g.value[3 * 4 + 1] = 2;
  StopDecision d = logic.update(g, mask);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, StopReason::kObstacle);
  EXPECT_EQ(d.blocked_cells, 1);
  // A value between the thresholds keeps it stopped (no chatter) ...
  g.value[3 * 4 + 1] = 7;
  for (int i = 0; i < 5; ++i) EXPECT_TRUE(logic.update(g, mask).stop) << i;
  // ... which it would not have started: from clear, 7 is traversable.
  StopLogic fresh(cc);
  EXPECT_FALSE(fresh.update(g, mask).stop);
  // Release only after clear_frames clear frames.
  g.value[3 * 4 + 1] = 12;
  EXPECT_EQ(logic.update(g, mask).reason, StopReason::kHolding);
  EXPECT_EQ(logic.update(g, mask).reason, StopReason::kHolding);
  EXPECT_FALSE(logic.update(g, mask).stop);
  // Obstacles outside the corridor do not matter.
  g.value[0] = 0;
  EXPECT_FALSE(logic.update(g, mask).stop);
}

TEST(StopLogic, BlindCorridorAndMismatchedGridStop) {
  CorridorConfig cc;
  cc.max_invalid_fraction = 0.5f;
  const CorridorMask mask = image_corridor(4, 4, cc);
  StopLogic logic(cc);
  Grid g = uniform(4, 4, 15);
  for (size_t i = 0; i < g.valid.size(); ++i)
    if (mask.inside[i]) g.valid[i] = 0;
  StopDecision d = logic.update(g, mask);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, StopReason::kNoView);
  d = logic.update(uniform(3, 4, 15), mask);
  EXPECT_TRUE(d.stop);
  EXPECT_EQ(d.reason, StopReason::kNoView);
}

}  // namespace
}  // namespace synet::bridge
