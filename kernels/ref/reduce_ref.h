// Reference reductions (sum, mean, L2, max) over any set of axes.
#pragma once

#include <cstdint>

namespace synet {

class ThreadPool;

enum class ReduceKind : uint8_t { kSum, kMean, kL2, kMax };

// The input shape with adjacent axes of the same kind (reduced or kept)
// merged, so typical cases become [kept, reduced] or [kept, reduced, kept].
struct ReduceParams {
  ReduceKind kind = ReduceKind::kSum;
  int rank = 0;
  int64_t dims[8] = {};
  bool reduced[8] = {};
};

// Builds the merged description from a shape and a reduced-axis mask.
ReduceParams make_reduce_params(ReduceKind kind, int rank, const int64_t* dims, const bool* reduced);

// y has one element per combination of kept axes, in their original order.
// An empty reduction yields 0 (sum, mean, L2) or -inf (max).
void reduce_f32_ref(const ReduceParams& p, const float* x, float* y, ThreadPool* pool);

}  // namespace synet
