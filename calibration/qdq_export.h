// Our INT8 calibration as a QDQ ONNX model: the original ONNX file with
// QuantizeLinear/DequantizeLinear pairs where our INT8 graph quantizes, so
// that ONNX Runtime (or any QDQ-aware runtime) runs the same quantization.
//
// For each planned Conv (qdq_plan.h), in the ONNX graph:
//   - a BatchNormalization right after it is folded away (its weights are
//     ours, already folded): ONNX Runtime cannot fold BN into a Conv whose
//     weights come through DequantizeLinear, and would then not make
//     QLinearConv;
//   - weights -> int8 initializer + DequantizeLinear(axis 0, our per-channel
//     scales max|w|/127, zero point 0);
//   - bias -> int32 initializer, scale x_scale * w_scale[c], zero point 0 +
//     DequantizeLinear (the form ONNX Runtime's QDQ selectors fuse);
//   - uint8 Q -> DQ with our scale and zero point on its input, its output
//     after the fused Add/activation, a residual's other input, and the Conv's
//     own output before a residual Add. Every consumer reads the DQ output.
// For each planned linear layer (a MatMul with constant B [K, F], its bias
// Add if ours fused one, or a Gemm with constant B):
//   - B -> int8 initializer in the node's own layout + DequantizeLinear with
//     our per-feature scales (MatMul and Gemm transB = 0: [K, F], axis 1;
//     Gemm transB = 1: [F, K], axis 0), zero point 0;
//   - the bias (Gemm's C, the Add's constant) -> int32, scale
//     x_scale * w_scale[f] + DequantizeLinear: without it ONNX Runtime keeps
//     a float-output layer a float Gemm (qdq_export.cpp says why);
//   - uint8 Q -> DQ on its input, and on its output (after the bias Add)
//     when ours keeps that in uint8.
// A tensor our INT8 graph keeps in float (a QConv or QLinear writing float32
// straight to FP32 ops) gets Q/DQ only with `quantize_float_outputs`: ONNX
// Runtime then fuses that Conv too (QLinearConv rather than a float Conv),
// at the cost of one extra rounding we do not do. A linear layer ONNX
// Runtime fuses either way (QGemm writes float).
// Graph inputs and outputs stay float32 with their names. Needs opset >= 13
// (per-axis DequantizeLinear); older models are refused, not upgraded, since
// an opset change alters other operators' signatures.
#pragma once

#include <cstddef>
#include <set>
#include <span>
#include <string>
#include <vector>

#include "qdq_plan.h"
#include "synet/status.h"

namespace synet::calib {

struct QdqExportOptions {
  bool quantize_float_outputs = false;
  // BatchNormalization nodes the importer did NOT fold (still in the fused
  // graph): a Conv before one of these keeps its BN in the export.
  std::set<std::string> unfolded_batchnorms;
};

struct QdqExportSummary {
  int convs = 0;            // Convs with int8 weights
  int linears = 0;          // MatMul / Gemm with int8 weights
  int folded_batchnorm = 0;
  int qdq_pairs = 0;        // activation Q -> DQ pairs
  int64_t opset = 0;
};

Expected<std::string> qdq_onnx_bytes(std::span<const std::byte> onnx, const QdqPlan& plan, const QdqExportOptions& options,
                                     QdqExportSummary* summary = nullptr);
// Convs only (no linear layers).
Expected<std::string> qdq_onnx_bytes(std::span<const std::byte> onnx, const std::vector<QdqConv>& convs,
                                     const QdqExportOptions& options, QdqExportSummary* summary = nullptr);
Status write_qdq_onnx(const std::string& onnx_path, const QdqPlan& plan, const std::string& out_path,
                      const QdqExportOptions& options, QdqExportSummary* summary = nullptr);

}  // namespace synet::calib
