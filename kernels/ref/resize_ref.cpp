#include "ref/resize_ref.h"

#include <algorithm>
#include <cmath>

#include "thread_pool.h"

namespace synet {

float resize_source_coord(ResizeCoord coord, int64_t x, int64_t in, int64_t out, float scale) {
  const auto xf = static_cast<float>(x);
  switch (coord) {
    case ResizeCoord::kHalfPixel: return (xf + 0.5f) / scale - 0.5f;
    case ResizeCoord::kPytorchHalfPixel: return out > 1 ? (xf + 0.5f) / scale - 0.5f : 0.f;
    case ResizeCoord::kAlignCorners: {
      // ONNX's length_resized is in * scale, unrounded, when scales are given
      // (and exactly `out` when sizes are): a 0.6x downsample of 4 divides by
      // 1.4, not by the rounded output size 2 - 1.
      (void)out;
      const float len = static_cast<float>(in) * scale;
      return len <= 1.f ? 0.f : xf * static_cast<float>(in - 1) / (len - 1.f);
    }
    case ResizeCoord::kAsymmetric: return xf / scale;
    case ResizeCoord::kTfHalfPixelForNn: return (xf + 0.5f) / scale;
  }
  return 0.f;
}

namespace {
int64_t nearest_index(ResizeNearest mode, float c) {
  const float fl = std::floor(c);
  switch (mode) {
    case ResizeNearest::kRoundPreferFloor: return static_cast<int64_t>(c == fl + 0.5f ? fl : std::round(c));
    case ResizeNearest::kRoundPreferCeil: return static_cast<int64_t>(c == fl + 0.5f ? fl + 1.f : std::round(c));
    case ResizeNearest::kFloor: return static_cast<int64_t>(fl);
    case ResizeNearest::kCeil: return static_cast<int64_t>(std::ceil(c));
  }
  return 0;
}
}  // namespace

ResizeAxisTable make_resize_axis(ResizeMode mode, ResizeCoord coord, ResizeNearest nearest, int64_t in, int64_t out,
                                 float scale) {
  ResizeAxisTable t;
  t.i0.resize(static_cast<size_t>(out));
  t.i1.resize(static_cast<size_t>(out));
  t.w1.resize(static_cast<size_t>(out));
  // Coordinates are clamped to a range well inside int64 before converting.
  const float lim = static_cast<float>(in) + 1.f;
  for (int64_t x = 0; x < out; ++x) {
    const float c = std::clamp(resize_source_coord(coord, x, in, out, scale), -lim, lim);
    const auto i = static_cast<size_t>(x);
    if (mode == ResizeMode::kNearest) {
      t.i0[i] = t.i1[i] = std::clamp<int64_t>(nearest_index(nearest, c), 0, in - 1);
      t.w1[i] = 0.f;
    } else {
      // Clamping both neighbours into the input is the same as ONNX's edge padding.
      const float fl = std::floor(c);
      const auto f = static_cast<int64_t>(fl);
      t.i0[i] = std::clamp<int64_t>(f, 0, in - 1);
      t.i1[i] = std::clamp<int64_t>(f + 1, 0, in - 1);
      t.w1[i] = c - fl;
    }
  }
  return t;
}

void resize2d_f32_ref(const ResizeParams& p, const float* x, float* y, ThreadPool* pool) {
  parallel_for(pool, p.planes * p.out_h, [&](int64_t begin, int64_t end) {
    for (int64_t r = begin; r < end; ++r) {
      const int64_t plane = r / p.out_h, oh = r % p.out_h;
      const float* xp = x + plane * p.in_h * p.in_w;
      float* yr = y + r * p.out_w;
      const auto h = static_cast<size_t>(oh);
      const float* x0 = xp + p.rows->i0[h] * p.in_w;
      if (p.mode == ResizeMode::kNearest) {
        for (int64_t ow = 0; ow < p.out_w; ++ow) yr[ow] = x0[p.cols->i0[static_cast<size_t>(ow)]];
        continue;
      }
      const float* x1 = xp + p.rows->i1[h] * p.in_w;
      const float ly = p.rows->w1[h];
      for (int64_t ow = 0; ow < p.out_w; ++ow) {
        const auto w = static_cast<size_t>(ow);
        const int64_t c0 = p.cols->i0[w], c1 = p.cols->i1[w];
        const float lx = p.cols->w1[w];
        const float top = x0[c0] + (x0[c1] - x0[c0]) * lx;
        const float bot = x1[c0] + (x1[c1] - x1[c0]) * lx;
        yr[ow] = top + (bot - top) * ly;
      }
    }
  });
}

}  // namespace synet
