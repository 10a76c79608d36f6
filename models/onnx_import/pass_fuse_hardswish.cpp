// Before opset 14 PyTorch exports nn.Hardswish as x * HardSigmoid(x) with
// alpha = 1/6, beta = 0.5; one HardSwish node lets Conv fusion absorb it.
#include <cmath>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

Status fuse_hardswish(Graph& g) {
  std::vector<uint8_t> remove(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& hs = g.nodes[i];
    if (remove[i] || hs.op != OpType::kHardSigmoid || hs.inputs.size() != 1 || hs.outputs.size() != 1 ||
        hs.inputs[0] < 0)
      continue;
    if (std::fabs(hs.attr_float("alpha", 0.2f) - 1.f / 6.f) > 1e-6f || std::fabs(hs.attr_float("beta", 0.5f) - 0.5f) > 1e-6f)
      continue;
    const TensorUses u = compute_uses(g);
    const int32_t x = hs.inputs[0];
    const int32_t k = u.sole_consumer(hs.outputs[0]);
    if (k < 0) continue;
    const Node& mul = g.nodes[static_cast<size_t>(k)];
    if (mul.op != OpType::kMul || mul.inputs.size() != 2 || mul.outputs.size() != 1) continue;
    const bool pair = (mul.inputs[0] == x && mul.inputs[1] == hs.outputs[0]) ||
                      (mul.inputs[1] == x && mul.inputs[0] == hs.outputs[0]);
    if (!pair || tensor(g, mul.outputs[0]).shape != tensor(g, x).shape) continue;
    Node fused;
    fused.name = mul.name;
    fused.op = OpType::kHardSwish;
    fused.inputs = {x};
    fused.outputs = mul.outputs;
    replace_matched(g, {static_cast<int32_t>(i), k}, k, std::move(fused), remove);
  }
  erase_nodes(g, remove);
  return {};
}

}  // namespace synet
