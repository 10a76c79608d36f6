// Reference inference-mode batch normalization over [batch, channels, spatial].
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct BatchNormParams {
  int64_t batch = 1, channels = 1, spatial = 1;
  float epsilon = 1e-5f;
};

// y = (x - mean) / sqrt(var + eps) * scale + bias, per channel.
void batchnorm_f32_ref(const BatchNormParams& p, const float* x, const float* scale, const float* bias,
                       const float* mean, const float* var, float* y, ThreadPool* pool);

}  // namespace synet
