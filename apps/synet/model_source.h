// Loads what a user points a command at: a .synet deploy file (mmap), or an
// .onnx model imported on the fly with the same passes as `synet convert`.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "synet/synet.h"

namespace synet::cli {

// `input_shapes` are "NAME:1x3x240x320" strings, used only for .onnx files.
// fuse_linear_layers = false imports linear layers without split outputs
// or a fused residual (for the INT8 quantizer, whose QLinear has one
// output and no float residual).
Expected<std::shared_ptr<const Model>> load_model_any(const std::string& path,
                                                      const std::vector<std::string>& input_shapes,
                                                      bool fuse_linear_layers = true);

}  // namespace synet::cli
