// Reference 2-D convolution (NCHW activations, OIHW weights), with the fused
// epilogue SyNeT's importer produces: + bias, + residual, then activation.
// ConvParams has every piece of geometry resolved so optimized kernels can
// take the same struct.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

enum class ConvActivation : uint8_t { kNone, kRelu, kClip, kHardSwish };

struct ConvParams {
  int64_t batch = 1;
  int64_t in_c = 1, in_h = 1, in_w = 1;
  int64_t out_c = 1, out_h = 1, out_w = 1;
  int64_t kernel_h = 1, kernel_w = 1;
  int64_t stride_h = 1, stride_w = 1;
  int64_t dilation_h = 1, dilation_w = 1;
  int64_t pad_top = 0, pad_left = 0;  // bottom/right padding is implied by out_h/out_w
  int64_t group = 1;
  ConvActivation activation = ConvActivation::kNone;
  float clip_min = 0.f, clip_max = 0.f;
};

// 1x1, stride 1, no padding, same size out as in: the im2col matrix is the
// input itself (each input channel plane is one row of B).
inline bool conv_is_pointwise(const ConvParams& p) {
  return p.kernel_h == 1 && p.kernel_w == 1 && p.stride_h == 1 && p.stride_w == 1 && p.pad_top == 0 &&
         p.pad_left == 0 && p.out_h == p.in_h && p.out_w == p.in_w;
}

// bias: [out_c] or nullptr; residual: same shape as y or nullptr.
// Parallel over batch x output channels; results do not depend on the thread count.
void conv2d_f32_ref(const ConvParams& p, const float* x, const float* w, const float* bias, const float* residual,
                    float* y, ThreadPool* pool);

// Applies the activation in place over n values (shared by other kernels that fuse the same epilogue).
void conv_activation_f32(ConvActivation act, float clip_min, float clip_max, float* y, int64_t n);

}  // namespace synet
