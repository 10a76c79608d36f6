// Element type conversion. float -> integer truncates toward zero and
// saturates to the target range (NaN -> 0) so no input is undefined
// behaviour; integer -> narrower integer wraps (two's complement); anything
// -> bool is (x != 0).
#pragma once

#include <cstdint>

#include "synet/tensor_types.h"
#include "thread_pool.h"

namespace synet::ref {

// Both dtypes must be defined. Returns false for an unknown combination.
bool cast_ref(DType from, DType to, const void* in, void* out, int64_t n, ThreadPool* pool);

}  // namespace synet::ref
