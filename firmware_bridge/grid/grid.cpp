#include "grid.h"

#include <algorithm>
#include <cmath>

namespace synet::bridge {

uint8_t CellQuantizer::quantize(float score) const {
  if (!(score > score_blocked)) return 0;  // also NaN: callers mark those invalid first
  if (score >= score_free) return kCellMax;
  const float t = (score - score_blocked) / (score_free - score_blocked);
  const int v = static_cast<int>(std::lround(t * kCellMax));
  return static_cast<uint8_t>(std::clamp(v, 0, static_cast<int>(kCellMax)));
}

float CellQuantizer::dequantize(uint8_t value) const {
  const float t = static_cast<float>(std::min<uint8_t>(value, kCellMax)) / kCellMax;
  return score_blocked + t * (score_free - score_blocked);
}

void Grid::resize(int r, int c) {
  rows = r;
  cols = c;
  value.resize(static_cast<size_t>(r * c));
  valid.resize(static_cast<size_t>(r * c));
}

void make_image_grid(const ScoreMapView& map, const ImageGridConfig& cfg, Grid* out) {
  out->resize(cfg.rows, cfg.cols);
  for (int r = 0; r < cfg.rows; ++r) {
    // Pixel rows [y0, y1) of this cell; at least one.
    int y0 = r * map.rows / cfg.rows, y1 = (r + 1) * map.rows / cfg.rows;
    if (y1 <= y0) y1 = std::min(map.rows, y0 + 1);
    for (int c = 0; c < cfg.cols; ++c) {
      int x0 = c * map.cols / cfg.cols, x1 = (c + 1) * map.cols / cfg.cols;
      if (x1 <= x0) x1 = std::min(map.cols, x0 + 1);
      double sum = 0;
      int n = 0, total = 0;
      for (int y = y0; y < y1; ++y)
        for (int x = x0; x < x1; ++x) {
          const float s = map.data[static_cast<size_t>(y) * static_cast<size_t>(map.cols) + static_cast<size_t>(x)];
          ++total;
          if (std::isfinite(s)) {
            sum += s;
            ++n;
          }
        }
      const size_t i = static_cast<size_t>(r * cfg.cols + c);
      const bool ok = total > 0 && n >= std::max(1, static_cast<int>(std::ceil(cfg.min_valid_fraction * total)));
      out->valid[i] = ok ? 1 : 0;
      out->value[i] = ok ? cfg.quant.quantize(static_cast<float>(sum / n)) : 0;
    }
  }
}

}  // namespace synet::bridge
