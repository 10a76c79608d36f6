// What a QDQ ONNX export of our INT8 model needs to know, read off the fused
// FP32 graph the quantizer started from and the INT8 graph it made
// (graph_quantizer.h). Kept apart from the ONNX rewrite (qdq_export.h) so
// that this half depends only on our Graph.
//
// One QdqConv per QConv and one QdqLinear per QLinear in the INT8 graph,
// named like the ONNX Conv / MatMul / Gemm node it came from (the importer
// keeps node names). Weights are the float weights the quantizer saw
// (BatchNorm already folded in; a linear layer's as the [features, K] rows
// graph_quantizer scales), so the per-channel scales the exporter derives are
// bit-identical to ours.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "graph.h"
#include "range_estimator.h"
#include "synet/status.h"

namespace synet::calib {

struct QdqConv {
  std::string node;        // the ONNX Conv node's name
  std::string activation;  // "", "relu" or "clip": fused after the (Add of the) Conv
  Shape w_shape;
  std::vector<float> weights;  // [M, C/group, kh, kw], BatchNorm folded
  std::vector<float> bias;     // [M]; empty when the Conv has none
  QuantParams x, y;            // input; output after the fused Add and activation
  bool y_float = false;        // our QConv writes float (no uint8 y in our graph)
  bool residual = false;       // a fused residual Add; then:
  QuantParams r;               //   the Add's other input
  QuantParams conv_out;        //   the Conv's own output, before the Add
};

// A linear layer (linear_match.h): Y = X · W + b, MatMul B [K, F] or Gemm B
// ([F, K] with transB = 1, else [K, F]).
struct QdqLinear {
  std::string node;      // the ONNX MatMul / Gemm node's name
  bool gemm = false;     // Gemm (else MatMul)
  bool trans_b = false;  // Gemm's transB
  int64_t k = 0, features = 0;
  std::vector<float> weights;  // [features, K] whatever the ONNX layout
  std::vector<float> bias;     // [features]; empty when none
  bool bias_add = false;       // MatMul: the bias is the Add after it (fused in our QLinear)
  QuantParams x, y;            // input; output after the bias
  bool y_float = false;        // our QLinear writes float (no uint8 y in our graph)
};

struct QdqPlan {
  std::vector<QdqConv> convs;
  std::vector<QdqLinear> linears;
  // INT8 in ours, float in the export: fused Attention ops with INT8 scores
  // (--int8-attention). Their Q·Kᵀ is a subgraph of ONNX ops there, which
  // the export does not rewrite; the caller says so.
  std::vector<std::string> float_in_qdq;
};

// A Conv the importer split by its Concat's inputs (pass_fuse_resize_conv:
// the trunk part stays a Conv, the upsampled pooled branches became a
// ResizeConv chain feeding its residual). The ONNX Conv still reads the whole
// Concat, so its QDQ needs the Concat's range and the whole weight, both from
// the unfused import.
struct QdqSplitConv {
  Shape w_shape;
  std::vector<float> weights;  // [M, C, kh, kw] over the Concat's channels, BatchNorm folded
  std::vector<float> bias;     // [M]; empty when none
  QuantParams x;               // the Concat's range
};

// Names of the Convs of `fp32` split that way, and of those that are INT8 in `int8`.
std::vector<std::string> split_convs(const Graph& fp32);
std::vector<std::string> qdq_split_convs(const Graph& fp32, const Graph& int8);

// Names of the INT8 Convs that fuse a residual Add. The fused graph has no
// tensor for such a Conv's own output, but a QDQ model needs its range
// (ONNX Runtime makes QLinearConv only when the Conv output goes into a
// QuantizeLinear, and QLinearAdd only with Q/DQ around the Add).
std::vector<std::string> qdq_residual_convs(const Graph& fp32, const Graph& int8);

// Every QConv and QLinear of `int8`. `ranges`: the calibration, by tensor
// index of `fp32`; `conv_out`: the pre-Add ranges of qdq_residual_convs, by
// Conv name; `split`: qdq_split_convs' unfused Convs, by name. An INT8 node the plan cannot trace back to `fp32` is an
// error, not a silent FP32 layer: the export would no longer be our calibration.
Expected<QdqPlan> plan_qdq(const Graph& fp32, const Graph& int8, const std::map<int32_t, QuantParams>& ranges,
                           const std::map<std::string, QuantParams>& conv_out,
                           const std::map<std::string, QdqSplitConv>& split = {});

}  // namespace synet::calib
