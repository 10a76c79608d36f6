// Per-tensor quantization at the edges of INT8 islands, as ONNX defines
// QuantizeLinear / DequantizeLinear (opset 10-13, per-tensor):
//   quantize:   q = saturate(nearbyint(x / scale) + zero_point)   (ties to even)
//   dequantize: x = float(q - zero_point) * scale
// saturate clamps to the 8-bit type; NaN quantizes to the zero point.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace synet {

class ThreadPool;

// One value's level before the cast: saturate(nearbyint(x / scale) + zp) in [lo, hi].
inline float quantize_level(float x, float scale, int32_t zero_point, float lo, float hi) {
  float v = x / scale;
  v = std::isnan(v) ? 0.f : std::nearbyint(v);
  v = v + static_cast<float>(zero_point);
  return std::clamp(v, lo, hi);
}

void quantize_u8_ref(const float* x, uint8_t* q, int64_t n, float scale, int32_t zero_point, ThreadPool* pool);
void quantize_s8_ref(const float* x, int8_t* q, int64_t n, float scale, int32_t zero_point, ThreadPool* pool);
void dequantize_u8_ref(const uint8_t* q, float* x, int64_t n, float scale, int32_t zero_point, ThreadPool* pool);
void dequantize_s8_ref(const int8_t* q, float* x, int64_t n, float scale, int32_t zero_point, ThreadPool* pool);

}  // namespace synet
