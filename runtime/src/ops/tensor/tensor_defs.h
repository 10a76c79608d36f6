// OpDef factories of the tensor-op families; tensor_ops.cpp collects them.
#pragma once

#include "ops/op_def.h"

namespace synet::tensor {

OpDef binary_def(OpType op);       // Add Sub Mul Div Pow Equal
OpDef unary_def(OpType op);        // Relu Sigmoid HardSigmoid HardSwish Erf Sqrt Neg Exp Tanh
OpDef clip_def();
OpDef where_def();
OpDef expand_def();
OpDef cast_def();
OpDef shape_def();
OpDef constant_of_shape_def();
OpDef range_def();
OpDef concat_def();
OpDef view_def(OpType op);         // Reshape Flatten Squeeze Unsqueeze Identity
OpDef transpose_def();
OpDef slice_def();
OpDef gather_def();
OpDef pad_def();
OpDef split_def();
OpDef quantize_linear_def();    // per-tensor uint8 / int8
OpDef dequantize_linear_def();

}  // namespace synet::tensor
