// Byte-generic N-D Pad (ONNX modes constant / reflect / edge). Pads may be
// negative (cropping). Reflect mirrors without repeating the border element
// and keeps mirroring when a pad exceeds the dimension, as numpy does.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "synet/tensor_types.h"
#include "thread_pool.h"

namespace synet::ref {

enum class PadMode : uint8_t { kConstant, kReflect, kEdge };

struct PadParams {
  int rank = 1;  // >= 1; a scalar is padded as shape [1]
  std::array<int64_t, kMaxRank> in_dims{};
  std::array<int64_t, kMaxRank> out_dims{};
  std::array<int64_t, kMaxRank> begin{};  // leading pad per dim (may be < 0)
  PadMode mode = PadMode::kConstant;
  size_t elem_size = 4;
};

// `value` is one element's bytes (constant mode). For reflect/edge every padded
// dim must be non-empty in the input (infer() checks).
void pad_ref(const PadParams& p, const void* in, const void* value, void* out, ThreadPool* pool);

}  // namespace synet::ref
