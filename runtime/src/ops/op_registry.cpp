#include "ops/op_def.h"
#include "str_cat.h"

namespace synet {

std::string NodeView::where() const {
  return cat("node '", node.name, "' (", op_type_name(node.op), "): ");
}

const OpDef* find_op_def(OpType op) {
  for (auto table : {compute_op_defs(), tensor_op_defs()}) {
    for (const OpDef& def : table)
      if (def.type == op) return &def;
  }
  return nullptr;
}

uint64_t node_macs(const Graph& g, const Node& node) {
  const OpDef* def = find_op_def(node.op);
  if (def == nullptr || def->macs == nullptr) return 0;
  std::vector<const TensorInfo*> ins;
  std::vector<TensorInfo*> outs;
  for (int32_t t : node.inputs) ins.push_back(t < 0 ? nullptr : &g.tensors[static_cast<size_t>(t)]);
  // macs() only reads; NodeView's outputs are writable because infer() shares the type.
  for (int32_t t : node.outputs) outs.push_back(const_cast<TensorInfo*>(&g.tensors[static_cast<size_t>(t)]));
  return def->macs(NodeView{node, ins, outs});
}

}  // namespace synet
