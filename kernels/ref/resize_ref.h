// Reference 2-D resize (nearest / bilinear) over NCHW planes. Coordinates
// are resolved once into per-axis source-index tables (ResizeAxisTable), so
// run() only gathers.
#pragma once

#include <cstdint>
#include <vector>

namespace synet {

class ThreadPool;

enum class ResizeMode : uint8_t { kNearest, kLinear };
enum class ResizeCoord : uint8_t { kHalfPixel, kPytorchHalfPixel, kAlignCorners, kAsymmetric, kTfHalfPixelForNn };
enum class ResizeNearest : uint8_t { kRoundPreferFloor, kRoundPreferCeil, kFloor, kCeil };

// For each output position: source indices (clamped into the input) and the
// weight of i1 (linear only; i0 gets 1 - w1).
struct ResizeAxisTable {
  std::vector<int64_t> i0, i1;
  std::vector<float> w1;
};

// `scale` is the ONNX scale (given, or out/in when sizes were given).
ResizeAxisTable make_resize_axis(ResizeMode mode, ResizeCoord coord, ResizeNearest nearest, int64_t in, int64_t out,
                                 float scale);

// Source coordinate of output index x per the ONNX coordinate_transformation_mode.
float resize_source_coord(ResizeCoord coord, int64_t x, int64_t in, int64_t out, float scale);

struct ResizeParams {
  int64_t planes = 1;  // batch * channels
  int64_t in_h = 1, in_w = 1, out_h = 1, out_w = 1;
  ResizeMode mode = ResizeMode::kNearest;
  const ResizeAxisTable* rows = nullptr;
  const ResizeAxisTable* cols = nullptr;
};

void resize2d_f32_ref(const ResizeParams& p, const float* x, float* y, ThreadPool* pool);

}  // namespace synet
