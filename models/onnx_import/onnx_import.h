// Offline ONNX -> Graph importer. Parses an ONNX model, resolves every shape
// statically (user-supplied input shapes override symbolic dims), folds
// constants and shape glue, and rewrites the graph into the ops the runtime
// executes (BatchNorm folded into Conv, Conv+Add+activation fused, LayerNorm
// and GELU recognised). Errors name the node, attribute or tensor at fault.
#pragma once

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "graph.h"
#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet {

struct ImportOptions {
  // NAME -> dims; overrides the ONNX file's (possibly symbolic) input dims.
  std::vector<std::pair<std::string, Shape>> input_shapes;
  bool fold_batchnorm = true;
  // Conv+Add+activation, LayerNorm and GELU pattern fusion.
  bool fuse = true;
  // With fuse: a linear layer cut by Slices writes the pieces as split
  // outputs (split_linear_outputs). `synet calibrate` turns it off: the
  // INT8 linear layer (QLinear) has a single output.
  bool split_linear_outputs = true;
  // With fuse: a linear layer's residual Add goes into its epilogue
  // (fuse_linear_residual). Off for `synet calibrate` too: QLinear takes
  // no float residual.
  bool fuse_linear_residual = true;
};

Expected<Graph> import_onnx_file(const std::string& path, const ImportOptions& options);
Expected<Graph> import_onnx_bytes(std::span<const std::byte> bytes, const ImportOptions& options);

// Parses the CLI shape syntax "NAME:1x3x240x320" (several may be joined with
// ',') and appends to options->input_shapes. The name ends at the last ':' so
// TF-style names like "input:0:1x3" work.
Status parse_input_shape_arg(std::string_view arg, ImportOptions* options);
// All of `args` (one per --input flag) -> ImportOptions with default flags.
Expected<ImportOptions> parse_input_shape_args(std::span<const std::string> args);

}  // namespace synet
