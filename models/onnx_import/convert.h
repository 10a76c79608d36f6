// `synet convert`: ONNX file -> .synet deploy file.
#pragma once

#include <string>

#include "onnx_import.h"
#include "synet/status.h"

namespace synet {

// Imports `onnx_path` and writes the deploy file to `out_path`. On success
// `summary` (if non-null) gets a short human-readable report: node and op
// counts, weight bytes, inputs and outputs with shapes.
Status convert_onnx_to_synet(const std::string& onnx_path, const std::string& out_path,
                             const ImportOptions& options, std::string* summary);

// The summary text for an imported graph (also used by tests and the CLI).
std::string graph_summary(const Graph& g);

}  // namespace synet
