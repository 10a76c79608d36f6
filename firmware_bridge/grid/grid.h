// Traversability grids: the score map reduced to cells a motor controller
// can use. Two kinds share one cell format (a 4-bit traversability value,
// 0 = blocked ... 15 = free, plus a validity flag):
//  - image grid: rows x cols rectangles of the score map, averaged;
//  - ground (bird's-eye) grid: cells in metres on the ground plane ahead of
//    the robot, each sampled from the score map through the flat-ground
//    homography (ground_projection.h).
// Cell storage is sized once; filling a grid never allocates.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace synet::bridge {

// A score map as the model produces it: row-major, rows x cols floats.
// Higher = more traversable; NaN marks pixels with no score.
struct ScoreMapView {
  const float* data = nullptr;
  int rows = 0, cols = 0;
};

// Maps a score to the 4-bit cell value: score_blocked and below -> 0,
// score_free and above -> 15, linear in between.
struct CellQuantizer {
  float score_blocked = 0.2f;
  float score_free = 0.8f;
  uint8_t quantize(float score) const;
  // The score at the centre of a cell value's bin (for tests and decoders).
  float dequantize(uint8_t value) const;
};

constexpr uint8_t kCellMax = 15;

struct Grid {
  int rows = 0, cols = 0;
  std::vector<uint8_t> value;  // rows*cols, row-major; row 0 = far (image top / farthest ground row)
  std::vector<uint8_t> valid;  // 1 = the cell saw enough valid pixels
  void resize(int r, int c);
  uint8_t at(int r, int c) const { return value[static_cast<std::size_t>(r * cols + c)]; }
  bool is_valid(int r, int c) const { return valid[static_cast<std::size_t>(r * cols + c)] != 0; }
};

struct ImageGridConfig {
  int rows = 12, cols = 16;
  CellQuantizer quant;
  // A cell is valid when at least this fraction of its pixels has a score.
  float min_valid_fraction = 0.5f;
};

// Averages each cell's pixels. out is resized to cfg.rows x cfg.cols
// (no allocation once it has that size). Cells smaller than one pixel
// (more cells than pixels) take the pixel under their centre.
void make_image_grid(const ScoreMapView& map, const ImageGridConfig& cfg, Grid* out);

}  // namespace synet::bridge
