// A per-tensor QuantizeLinear that is the only reader of a Concat moves
// above it: each Concat input is quantized on its own (same scale and zero
// point) and the Concat joins uint8 tensors, writing the quantized tensor
// directly. Quantization is elementwise, so the bytes are the same; what
// changes is the traffic: lort_r50_psp's PSP head wrote its 4096-channel
// concat as 19.6 MB of floats and read it back to quantize it, now it moves
// a quarter of that.
#pragma once

#include "graph.h"

namespace synet::calib {

// Rewrites g in place; returns how many Concats now join uint8 tensors.
// The float tensors the Concats wrote are left unused: run
// eliminate_dead_code (models/onnx_import/passes.h) after.
int quantize_before_concat(Graph& g);

}  // namespace synet::calib
