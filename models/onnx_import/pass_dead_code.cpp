#include <unordered_set>
#include <vector>

#include "passes.h"

namespace synet {

Status eliminate_dead_code(Graph& g) {
  const size_t nt = g.tensors.size();
  std::vector<uint8_t> live(nt, 0);
  for (int32_t t : g.outputs) live[static_cast<size_t>(t)] = 1;
  std::vector<uint8_t> dead_node(g.nodes.size(), 1);
  for (size_t i = g.nodes.size(); i-- > 0;) {
    const Node& n = g.nodes[i];
    bool needed = false;
    for (int32_t t : n.outputs) needed = needed || (t >= 0 && live[static_cast<size_t>(t)]);
    if (!needed) continue;
    dead_node[i] = 0;
    for (int32_t t : n.inputs)
      if (t >= 0) live[static_cast<size_t>(t)] = 1;
  }
  std::vector<Node> nodes;
  for (size_t i = 0; i < g.nodes.size(); ++i)
    if (!dead_node[i]) nodes.push_back(std::move(g.nodes[i]));
  g.nodes = std::move(nodes);

  // Renumber: graph inputs first (an unused input is still part of the
  // interface), then tensors in order of first appearance.
  std::vector<int32_t> remap(nt, -1);
  std::vector<TensorInfo> tensors;
  auto keep = [&](int32_t& t) {
    if (t < 0) return;
    int32_t& r = remap[static_cast<size_t>(t)];
    if (r < 0) {
      r = static_cast<int32_t>(tensors.size());
      tensors.push_back(std::move(g.tensors[static_cast<size_t>(t)]));
    }
    t = r;
  };
  for (int32_t& t : g.inputs) keep(t);
  for (Node& n : g.nodes) {
    for (int32_t& t : n.inputs) keep(t);
    for (int32_t& t : n.outputs) keep(t);
  }
  for (int32_t& t : g.outputs) keep(t);
  g.tensors = std::move(tensors);

  std::unordered_set<const std::byte*> used_data;
  for (const TensorInfo& t : g.tensors)
    if (t.is_constant() && t.data) used_data.insert(t.data);
  std::vector<std::shared_ptr<AlignedBuffer>> storage;
  for (auto& b : g.storage)
    if (used_data.count(b->data())) storage.push_back(std::move(b));
  g.storage = std::move(storage);
  return {};
}

}  // namespace synet
