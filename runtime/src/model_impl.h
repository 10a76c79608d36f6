// Internal state of a loaded Model, shared by the session and the C API.
#pragma once

#include <cstddef>
#include <vector>

#include "graph.h"
#include "synet/synet.h"

namespace synet {

struct Model::Impl {
  Graph graph;
  std::vector<TensorDesc> inputs;
  std::vector<TensorDesc> outputs;
  size_t weight_bytes = 0;
  // Read-only mapping of the deploy file that constant tensors point into
  // (nullptr when the model came from a caller buffer or an in-memory graph).
  void* mapping = nullptr;
  size_t mapping_bytes = 0;
};

// Checks that every node has an op definition and that re-running each op's
// shape inference reproduces the dtypes and shapes the graph records. This is
// what makes a structurally valid but semantically hostile file (a Conv whose
// weights do not fit its input, say) fail at load instead of at run().
Status verify_graph_semantics(const Graph& graph);

}  // namespace synet
