// Reduction over the middle axis of [outer, red, inner] (inner >= 1): each
// output y[o][j] reduces x[o][0..red)[j]. The score head's ReduceL2 and
// ReduceSum over 128 channels of a 30x40 map have this form; the generic
// reference decomposes every element's index and took 0.4 ms there. Same
// arithmetic as ref/reduce_ref.h (double accumulators, r ascending, NaN
// kept by max), so the results are bit-identical; the inner loop runs over
// contiguous j and vectorises.
#pragma once

#include <cstdint>

#include "ref/reduce_ref.h"

namespace synet {

// Whether p (merged) is [red, inner] or [outer, red, inner] with a non-empty
// reduction; fills the three extents.
bool reduce_rows_shape(const ReduceParams& p, int64_t* outer, int64_t* red, int64_t* inner);

void reduce_rows_f32(ReduceKind kind, int64_t outer, int64_t red, int64_t inner, const float* x, float* y,
                     ThreadPool* pool);

}  // namespace synet
