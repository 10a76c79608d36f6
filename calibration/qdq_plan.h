// What a QDQ ONNX export of our INT8 model needs to know, read off the fused
// FP32 graph the quantizer started from and the INT8 graph it made
// (graph_quantizer.h). Kept apart from the ONNX rewrite (qdq_export.h) so
// that this half depends only on our Graph.
//
// One QdqConv per QConv in the INT8 graph, named like the ONNX Conv node it
// came from (the importer keeps node names). Weights are the float weights
// the quantizer saw (BatchNorm already folded in), so the per-channel scales
// the exporter derives are bit-identical to ours.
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

// Names of the INT8 Convs that fuse a residual Add. The fused graph has no
// tensor for such a Conv's own output, but a QDQ model needs its range
// (ONNX Runtime makes QLinearConv only when the Conv output goes into a
// QuantizeLinear, and QLinearAdd only with Q/DQ around the Add).
std::vector<std::string> qdq_residual_convs(const Graph& fp32, const Graph& int8);

// `ranges`: the calibration, by tensor index of `fp32`; `conv_out`: the
// pre-Add ranges of qdq_residual_convs, by Conv name. INT8 nodes other than
// QConv (none today) are listed in `skipped` and stay FP32 in the export.
Expected<std::vector<QdqConv>> plan_qdq_convs(const Graph& fp32, const Graph& int8,
                                              const std::map<int32_t, QuantParams>& ranges,
                                              const std::map<std::string, QuantParams>& conv_out,
                                              std::vector<std::string>* skipped = nullptr);

}  // namespace synet::calib
