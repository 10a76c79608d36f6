// Byte-generic Gather along one axis: data is [outer, axis_dim, inner], the
// output [outer, num_indices, inner].
#pragma once

#include <cstddef>
#include <cstdint>

#include "thread_pool.h"

namespace synet::ref {

struct GatherParams {
  int64_t outer = 1;
  int64_t axis_dim = 0;
  int64_t num_indices = 0;
  size_t inner_bytes = 0;
  bool indices_int64 = true;  // else int32
};

// Returns -1 on success, else the position of the first index outside
// [-axis_dim, axis_dim) (nothing is written then). Negative indices wrap.
int64_t gather_ref(const GatherParams& p, const void* data, const void* indices, void* out, ThreadPool* pool);

}  // namespace synet::ref
