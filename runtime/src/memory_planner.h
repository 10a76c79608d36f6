// Static memory planning: every non-constant tensor and every per-op scratch
// area gets a fixed offset in one arena, decided once when a session is made.
//
// 1. Buffers. Each tensor starts as its own buffer. A view op's output (Reshape
//    & co.) joins its input's buffer; an in-place-capable elementwise op's
//    output joins input 0's buffer when that input dies at this node. Graph
//    inputs and outputs are never overwritten in place, and a view that is a
//    graph output gets its own buffer (so a caller-bound output is filled).
// 2. Lifetimes. A buffer lives from the step that first writes it to the last
//    step that reads any of its tensors; graph inputs for the whole run (a
//    caller may run again on the same input), graph outputs to the end; scratch only during its node's step.
// 3. Offsets. Greedy by size (largest first), each at the lowest 64-byte
//    aligned offset that does not overlap a placed buffer with an overlapping
//    lifetime (the TFLM / XNNPACK scheme).
// The lower bound reported is the largest total of live buffer bytes at any
// step; no plan with these lifetimes can be smaller.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "graph.h"

namespace synet {

constexpr size_t kArenaAlignment = 64;

struct MemoryPlan {
  // Per tensor: the buffer it lives in (-1 for constants).
  std::vector<int32_t> tensor_buffer;
  std::vector<size_t> buffer_offset;  // per buffer
  std::vector<size_t> buffer_bytes;   // per buffer (aligned)
  std::vector<int32_t> node_scratch_buffer;  // per node, -1 when none
  size_t arena_bytes = 0;
  size_t lower_bound_bytes = 0;
  size_t max_scratch_bytes = 0;
};

// `scratch_bytes[n]` is node n's per-run scratch need.
MemoryPlan plan_memory(const Graph& graph, const std::vector<size_t>& scratch_bytes);

}  // namespace synet
