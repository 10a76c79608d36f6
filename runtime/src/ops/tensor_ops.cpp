// The tensor-op group: elementwise math, activations, data movement and shape
// glue. Each family lives in ops/tensor/; this file only lists them.
#include "ops/op_def.h"
#include "ops/tensor/tensor_defs.h"

namespace synet {

std::span<const OpDef> tensor_op_defs() {
  using namespace tensor;
  static const OpDef kDefs[] = {
      binary_def(OpType::kAdd),
      binary_def(OpType::kSub),
      binary_def(OpType::kMul),
      binary_def(OpType::kDiv),
      binary_def(OpType::kPow),
      binary_def(OpType::kEqual),
      unary_def(OpType::kRelu),
      unary_def(OpType::kSigmoid),
      unary_def(OpType::kHardSigmoid),
      unary_def(OpType::kHardSwish),
      unary_def(OpType::kErf),
      unary_def(OpType::kSqrt),
      unary_def(OpType::kNeg),
      unary_def(OpType::kExp),
      unary_def(OpType::kTanh),
      clip_def(),
      where_def(),
      expand_def(),
      cast_def(),
      shape_def(),
      constant_of_shape_def(),
      range_def(),
      concat_def(),
      view_def(OpType::kReshape),
      view_def(OpType::kFlatten),
      view_def(OpType::kSqueeze),
      view_def(OpType::kUnsqueeze),
      view_def(OpType::kIdentity),
      transpose_def(),
      slice_def(),
      gather_def(),
      pad_def(),
      split_def(),
      quantize_linear_def(),
      dequantize_linear_def(),
  };
  return kDefs;
}

}  // namespace synet
