// Reference exact GELU: 0.5 * x * (1 + erf(x / sqrt(2))).
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

void gelu_f32_ref(const float* x, float* y, int64_t n, ThreadPool* pool);

}  // namespace synet
