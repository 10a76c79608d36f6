// Reference 2-D pooling over NCHW planes, plus global average pooling.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct PoolParams {
  int64_t planes = 1;  // batch * channels
  int64_t in_h = 1, in_w = 1;
  int64_t out_h = 1, out_w = 1;
  int64_t kernel_h = 1, kernel_w = 1;
  int64_t stride_h = 1, stride_w = 1;
  int64_t dilation_h = 1, dilation_w = 1;
  int64_t pad_top = 0, pad_left = 0, pad_bottom = 0, pad_right = 0;
  // AveragePool: divide by the taps inside the padded input (1) or inside the input only (0).
  bool count_include_pad = false;
};

// A window with no tap inside the input yields -inf (max) or 0 (average).
void maxpool2d_f32_ref(const PoolParams& p, const float* x, float* y, ThreadPool* pool);
// The same on uint8 (the levels of one quantized tensor: max commutes with
// the monotonic quantization, so this is exact); a window with no tap
// inside the input yields 0.
void maxpool2d_u8_ref(const PoolParams& p, const uint8_t* x, uint8_t* y, ThreadPool* pool);
void avgpool2d_f32_ref(const PoolParams& p, const float* x, float* y, ThreadPool* pool);

// y[i] = mean of x[i*inner .. (i+1)*inner) for i in [0, outer).
void global_avgpool_f32_ref(const float* x, float* y, int64_t outer, int64_t inner, ThreadPool* pool);

}  // namespace synet
