// Reference layer normalization over the trailing `norm` elements of each row.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct LayerNormParams {
  int64_t rows = 1, norm = 1;
  float epsilon = 1e-5f;
};

// scale: [norm]; bias: [norm] or nullptr.
void layernorm_f32_ref(const LayerNormParams& p, const float* x, const float* scale, const float* bias, float* y,
                       ThreadPool* pool);

}  // namespace synet
