// MaxPool on uint8 (ref/pool_ref.h's maxpool2d_u8_ref is the definition).
// Separable: a window's maximum is the maximum over its rows of each row's
// maximum over its columns. Per output row the kh input rows are first
// reduced column by column (contiguous bytes: the compiler vectorises it to
// byte max), then each output takes the maximum over its kw taps of that
// row. Lets a MaxPool between two INT8 convolutions (the ResNet stem's) stay
// in the INT8 island instead of a float round trip.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ref/pool_ref.h"

namespace synet {

class ThreadPool;

size_t qmaxpool2d_scratch_bytes(const PoolParams& p, int threads);

// scratch: qmaxpool2d_scratch_bytes(p, threads); uses at most `threads` threads.
void qmaxpool2d_u8(const PoolParams& p, const uint8_t* x, uint8_t* y, void* scratch, int threads, ThreadPool* pool);

}  // namespace synet
