// Rewrites an FP32 graph into the INT8 graph the runtime executes, given an
// activation range for each tensor that needs one (range_estimator.h).
//
// Every Conv whose activation is none, ReLU or Clip (ReLU6: the output clamp
// at the nearest levels) and whose weights are constant
// becomes a QConv (ops/compute/qconv_op.cpp): int8 weights, symmetric per
// output channel; uint8 activations with the tensor's zero point; bias,
// residual add and ReLU fused into the requantisation. Everything else stays
// FP32. At the edges of the INT8 islands:
//   - a Conv input that is FP32 gets one QuantizeLinear (shared by all its
//     quantized consumers);
//   - a QConv output that something FP32 reads (or a graph output) is either
//     produced directly in float (QConv output = float32, when no quantized
//     consumer reads it) or dequantised once by a DequantizeLinear.
// Linear layers (MatMul / Gemm with a constant 2-D weight, linear_match.h)
// become QLinear (ops/compute/qlinear_op.cpp) by the same rules: int8
// weights per output feature, the bias (Gemm's C, or MatMul's following bias
// Add) fused; they have no residual or activation of their own.
// With int8_attention (opt-in) the fused Attention op gets INT8 scores
// (q_scale, q_zero_point, k_scale: Q·Kᵀ on uint8 Q and symmetric int8 K,
// ref/attention_ref.h) from its Q and K ranges; its softmax and P·V stay
// FP32, since a uint8 P loses most of a ViT row's small probabilities. Q and
// K stay float tensors: the op quantizes them itself, so the head-split glue
// before it is untouched. Opt-in because on the x86 CPUs measured it costs
// some accuracy for ~1 % of a ViT's time (docs/calibration.md, "INT8 attention").
// Graph inputs and outputs keep their FP32 dtype, names and shapes, so a
// quantized model is a drop-in replacement for the FP32 one.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "graph.h"
#include "range_estimator.h"
#include "synet/status.h"

namespace synet::calib {

// Why a Conv stays FP32 ("" when it can be quantized).
std::string conv_fp32_reason(const Graph& g, const Node& n);

// The tensors quantize_graph needs ranges for: each quantizable Conv's input,
// residual and output, each quantizable linear layer's input and output
// (after its fused bias), each Attention's Q and K, in node order, without
// repeats.
std::vector<int32_t> tensors_needing_ranges(const Graph& g, const std::set<std::string>& keep_fp32 = {},
                                            bool int8_attention = false);

// The names of every Conv, MatMul, Gemm and Attention that quantize_graph
// would turn into QConv / QLinear / INT8 scores (the candidates of mixed
// precision), in node order.
std::vector<std::string> quantizable_nodes(const Graph& g, const std::set<std::string>& keep_fp32 = {},
                                           bool int8_attention = false);

struct QuantizeOptions {
  std::set<std::string> keep_fp32;  // Conv / MatMul / Gemm node names to leave in FP32 (asked for)
  std::set<std::string> sensitive;  // ... and those mixed precision sent back to FP32
  bool int8_attention = false;      // INT8 scores for the Attention ops (opt-in, see above)
};

struct QuantizeSummary {
  int quantized = 0;                // Convs now QConv
  std::vector<std::string> fp32;    // "name: reason" for Convs left in FP32
  int quantized_linear = 0;              // MatMul / Gemm now QLinear
  std::vector<std::string> fp32_linear;  // "name: reason" for MatMul / Gemm left in FP32
  int quantized_attention = 0;              // fused Attention ops with INT8 scores (Q·Kᵀ)
  std::vector<std::string> fp32_attention;  // "name: reason" for those left in FP32
  int quantized_resize_conv = 0;             // ResizeConv (PSP branches) with an INT8 GEMM
  int quantize_nodes = 0, dequantize_nodes = 0;
};

// `ranges` maps tensor index (in g) -> uint8 parameters; every tensor of
// tensors_needing_ranges(g, keep_fp32) must be there.
Expected<Graph> quantize_graph(const Graph& g, const std::map<int32_t, QuantParams>& ranges,
                               const QuantizeOptions& options, QuantizeSummary* summary = nullptr);

}  // namespace synet::calib
