// Reference softmax over the middle axis of an [outer, dim, inner] view.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

struct SoftmaxParams {
  int64_t outer = 1, dim = 1, inner = 1;
};

// Numerically stable: subtracts the maximum before exponentiating.
void softmax_f32_ref(const SoftmaxParams& p, const float* x, float* y, ThreadPool* pool);

}  // namespace synet
