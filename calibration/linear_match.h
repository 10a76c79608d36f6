// Which MatMul / Gemm nodes are INT8 linear layers (QLinear, ops/compute/
// qlinear_op.cpp), and what they compute: Y[.., f] = X[.., :] · W[f, :] + b[f].
//   - MatMul(X, B[, bias]): B a constant 2-D [K, F] weight (X's leading axes
//     are tokens). The bias is the MatMul's third input when the importer
//     fused it (fuse_matmul_bias); otherwise a following Add of a constant
//     per-feature vector, when it is the MatMul output's only reader, is the
//     bias and is fused (ONNX exports of Linear on 3-D activations are
//     MatMul + Add).
//   - Gemm(X, B, C): transA = 0, alpha = beta = 1, B constant ([K, F], or
//     [F, K] with transB = 1), C absent or a constant [F] / [1, F] bias.
// Everything else stays FP32 with a reason (attention's Q·Kᵀ and P·V have an
// activation as second operand: "second operand is not a constant 2-D weight").
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "graph.h"

namespace synet::calib {

// Why a MatMul / Gemm stays FP32 ("" when it can be quantized).
std::string linear_fp32_reason(const Graph& g, const Node& n);

struct LinearMatch {
  int32_t x = -1;         // input tensor [.., K]
  int32_t y = -1;         // the tensor the QLinear writes (the bias Add's output when fused)
  int64_t k = 0, features = 0;
  int32_t bias = -1;      // constant float tensor with `features` values, or -1
  int fused_add = -1;     // node index of the fused bias Add, or -1
};

// For a node linear_fp32_reason accepts. `readers[t]`: how many node inputs
// read tensor t (graph outputs count as readers too).
LinearMatch match_linear(const Graph& g, size_t node_index, const std::vector<int>& readers);

// readers[t] for match_linear.
std::vector<int> count_readers(const Graph& g);

// The weights as [features, K] floats (MatMul's [K, F] transposed).
std::vector<float> linear_weights_fk(const Graph& g, const Node& n, const LinearMatch& m);

}  // namespace synet::calib
