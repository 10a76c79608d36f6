#include "graph_edit.h"
#include "node_eval.h"
#include "passes.h"
#include "str_cat.h"

namespace synet {

namespace {
// Folding a node whose output is this large would bloat the deploy file
// (e.g. a ConstantOfShape filling a feature map); it runs at load instead.
constexpr size_t kMaxFoldedBytes = size_t{16} << 20;
}  // namespace

Status resolve_shapes_and_fold(Graph& g) {
  SYNET_RETURN_IF_ERROR(topo_sort(g));
  std::vector<uint8_t> folded(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& node = g.nodes[i];
    std::vector<TensorInfo*> outs;
    for (int32_t t : node.outputs) outs.push_back(&g.tensors[static_cast<size_t>(t)]);
    SYNET_RETURN_IF_ERROR(infer_node(g, node, outs));

    if (node.op == OpType::kShape && !node.inputs.empty() && node.inputs[0] >= 0 && node.outputs.size() == 1) {
      SYNET_RETURN_IF_ERROR(fold_shape_node(g, node));
      folded[i] = 1;
      continue;
    }
    bool all_const = true;
    for (int32_t t : node.inputs) all_const = all_const && (t < 0 || g.tensors[static_cast<size_t>(t)].is_constant());
    size_t out_bytes = 0;
    for (const TensorInfo* o : outs) out_bytes += o->nbytes();
    if (!all_const || out_bytes > kMaxFoldedBytes) continue;
    SYNET_RETURN_IF_ERROR(fold_node(g, node));
    folded[i] = 1;
  }
  erase_nodes(g, folded);
  return {};
}

}  // namespace synet
