#include "graph_edit.h"
#include "passes.h"

namespace synet {

Status remove_identity(Graph& g) {
  std::vector<uint8_t> remove(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    Node& node = g.nodes[i];
    if (node.op != OpType::kIdentity || node.inputs.size() != 1 || node.outputs.size() != 1 || node.inputs[0] < 0)
      continue;
    const int32_t in = node.inputs[0];
    const int32_t out = node.outputs[0];
    TensorUses uses = compute_uses(g);
    if (!uses.is_graph_output[static_cast<size_t>(out)]) {
      replace_reads(g, out, in);
      remove[i] = 1;
      node.inputs.clear();  // so later iterations' use counts ignore it
      node.outputs.clear();
      continue;
    }
    // The output name is part of the model's interface: keep it by renaming
    // the producer's output instead, when the input is a plain intermediate.
    const int32_t p = uses.producer[static_cast<size_t>(in)];
    if (p < 0 || uses.is_graph_output[static_cast<size_t>(in)]) continue;  // input/constant: keep the copy
    for (int32_t& t : g.nodes[static_cast<size_t>(p)].outputs)
      if (t == in) t = out;
    replace_reads(g, in, out);
    remove[i] = 1;
    node.inputs.clear();  // so later iterations' use counts ignore it
    node.outputs.clear();
  }
  erase_nodes(g, remove);
  return {};
}

}  // namespace synet
