// Running one node's OpDef offline: shape inference, and evaluation of nodes
// whose inputs are all constant (constant folding).
#pragma once

#include <vector>

#include "graph.h"
#include "synet/status.h"

namespace synet {

// Calls the op's infer() with `outputs[k]` standing for node.outputs[k]
// (reset to undefined first). Errors carry the node's name.
Status infer_node(const Graph& g, const Node& node, std::vector<TensorInfo*>& outputs);

// Evaluates `node` (all present inputs constant, outputs already inferred)
// and turns its outputs into constants owned by g.storage.
Status fold_node(Graph& g, const Node& node);

// Shape is static: turns its output into a constant without running it.
Status fold_shape_node(Graph& g, const Node& node);

}  // namespace synet
