// Byte-generic broadcasting moves: Where (select) and Expand (replicate).
// Element sizes 1, 2, 4 and 8 bytes.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ref/broadcast_ref.h"

namespace synet::ref {

// Plan operands: 0 = cond (bool bytes), 1 = x, 2 = y.
void where_ref(const BroadcastPlan& plan, const uint8_t* cond, const void* x, const void* y, void* out,
               size_t elem_size, ThreadPool* pool);
// Plan operand 0 = the input.
void expand_ref(const BroadcastPlan& plan, const void* in, void* out, size_t elem_size, ThreadPool* pool);

}  // namespace synet::ref
