// Binary elementwise kernels with numpy broadcasting (Add, Sub, Mul, Div, Pow,
// Equal). Integer arithmetic wraps (two's complement) instead of being UB.
#pragma once

#include "ref/broadcast_ref.h"
#include "synet/status.h"

namespace synet::ref {

enum class BinaryOp : uint8_t { kAdd, kSub, kMul, kDiv, kPow, kEqual };

// a/b dtypes must be a combination that the op's infer() accepted. `out` may
// alias `a` when a has the output's shape. Integer Div returns RuntimeError if
// any divisor element is zero (b_numel is b's element count).
Status binary_ref(BinaryOp op, DType a_type, DType b_type, const BroadcastPlan& plan, const void* a, const void* b,
                  int64_t b_numel, void* out, ThreadPool* pool);

}  // namespace synet::ref
