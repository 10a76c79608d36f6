#include "score_map.h"

#include <cmath>
#include <string>

namespace synet::app {

Expected<ScoreMapper> ScoreMapper::create(const Shape& s, std::vector<float> prototype) {
  ScoreMapper m;
  int64_t c = 1, h = 0, w = 0;
  if (s.rank == 4 && s[0] == 1) {
    c = s[1];
    h = s[2];
    w = s[3];
  } else if (s.rank == 3 && s[0] == 1) {
    h = s[1];
    w = s[2];
  } else if (s.rank == 2) {
    h = s[0];
    w = s[1];
  } else {
    return Unsupported("model output has shape " + s.to_string() +
                       "; expected a score map [1,1,H,W] / [1,H,W] / [H,W] or features [1,C,H,W]");
  }
  if (h < 1 || w < 1 || h * w > (int64_t{1} << 24)) return Unsupported("model output map " + s.to_string() + " is empty or too large");
  if (prototype.empty() && c != 1)
    return InvalidArgument("model output " + s.to_string() + " has " + std::to_string(c) +
                           " channels: give the config a 'prototype' vector of that length to score them");
  if (!prototype.empty() && static_cast<int64_t>(prototype.size()) != c)
    return InvalidArgument("config prototype has " + std::to_string(prototype.size()) + " values but the model outputs " +
                           std::to_string(c) + " channels (" + s.to_string() + ")");
  if (!prototype.empty()) {
    double n = 0;
    for (float v : prototype) n += static_cast<double>(v) * v;
    if (!(n > 0) || !std::isfinite(n)) return InvalidArgument("config prototype must be a finite, non-zero vector");
    for (float& v : prototype) v = static_cast<float>(v / std::sqrt(n));
  }
  m.rows_ = static_cast<int>(h);
  m.cols_ = static_cast<int>(w);
  m.channels_ = static_cast<int>(c);
  m.prototype_ = std::move(prototype);
  m.map_.assign(static_cast<size_t>(h * w), 0.f);
  return m;
}

bool ScoreMapper::compute(const float* out) {
  const size_t plane = map_.size();
  bool finite = true;
  if (prototype_.empty()) {
    for (size_t i = 0; i < plane; ++i) {
      map_[i] = out[i];
      finite &= std::isfinite(out[i]);
    }
    return finite;
  }
  // Cosine per pixel over channels (NCHW: channel planes apart).
  for (size_t i = 0; i < plane; ++i) {
    double dot = 0, nn = 0;
    for (int c = 0; c < channels_; ++c) {
      const float v = out[static_cast<size_t>(c) * plane + i];
      dot += static_cast<double>(v) * prototype_[static_cast<size_t>(c)];
      nn += static_cast<double>(v) * v;
    }
    const float s = nn > 0 ? static_cast<float>(dot / std::sqrt(nn)) : 0.f;
    map_[i] = s;
    finite &= std::isfinite(s);
  }
  return finite;
}

}  // namespace synet::app
