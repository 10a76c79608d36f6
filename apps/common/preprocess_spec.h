// How a camera frame becomes the model's input tensor: size, resize mode,
// channel order, scale, mean and std. Stored in the deploy file's metadata
// (keys "preprocess.*", see docs/deploy-format.md) so inference, calibration
// and evaluation all prepare images the same way. Dependency-free; the
// OpenCV implementation is apps/vision/preprocess.h.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "synet/status.h"

namespace synet {
class Model;
}

namespace synet::app {

struct PreprocessSpec {
  int width = 0, height = 0;  // model input size (0 = take it from the input tensor's shape)
  bool letterbox = false;     // keep aspect ratio and pad (value pad_value) instead of stretching
  bool rgb = true;            // channel order the model expects (camera frames arrive as BGR)
  float scale = 1.f / 255.f;  // applied to 8-bit pixel values before mean/std
  std::array<float, 3> mean{0.485f, 0.456f, 0.406f};
  std::array<float, 3> stddev{0.229f, 0.224f, 0.225f};
  float pad_value = 0.f;  // letterbox border, in output (normalized) units
  std::string describe() const;
};

// From a model: its metadata where present, else defaults (ImageNet mean/std,
// RGB, stretch) with the size from the first input's shape [1, 3, H, W].
Expected<PreprocessSpec> preprocess_from_model(const Model& model);

// Key/value pairs for a deploy file's metadata.
std::vector<std::pair<std::string, std::string>> preprocess_to_metadata(const PreprocessSpec& s);

// Parses "preprocess.*" pairs (other keys are ignored) over `base`.
Expected<PreprocessSpec> preprocess_from_metadata(const std::vector<std::pair<std::string, std::string>>& kv,
                                                  PreprocessSpec base);

}  // namespace synet::app
