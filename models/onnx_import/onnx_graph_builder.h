// ONNX GraphProto -> synet Graph (before shape resolution): constants,
// inputs with static shapes, nodes mapped onto runtime ops.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <onnx/onnx_pb.h>

#include "graph.h"
#include "onnx_import.h"
#include "synet/status.h"

namespace synet {

struct BuiltGraph {
  Graph graph;
  // Per graph output: the dims the file declares, when all are concrete.
  std::vector<std::optional<Shape>> declared_output_shapes;
};

// `base_dir` locates external tensor data ("" = not allowed).
Expected<BuiltGraph> build_graph(const onnx::ModelProto& model, int64_t opset, const ImportOptions& options,
                                 const std::string& base_dir);

}  // namespace synet
