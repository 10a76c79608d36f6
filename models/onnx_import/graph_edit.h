// Small helpers shared by the graph passes: use/def queries, constant
// inspection, node removal and topological sorting.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "graph.h"
#include "synet/status.h"

namespace synet {

// Who produces and who reads each tensor. Valid until the graph changes.
struct TensorUses {
  std::vector<int32_t> producer;                // node index, -1 if none
  std::vector<std::vector<int32_t>> consumers;  // node index per use (a node reading twice appears twice)
  std::vector<uint8_t> is_graph_output;

  // The only node that reads `t`, or -1 when `t` has several uses, no use,
  // or is a graph output (so it must stay materialised).
  int32_t sole_consumer(int32_t t) const;
  size_t use_count(int32_t t) const;
};
TensorUses compute_uses(const Graph& g);

const TensorInfo& tensor(const Graph& g, int32_t t);
// A constant float32/int64/int32 tensor with one element -> its value.
bool constant_scalar(const Graph& g, int32_t t, double* value);
bool is_const_f32(const Graph& g, int32_t t);

// Replaces every read of `from` by `to` in node inputs (not graph outputs).
void replace_reads(Graph& g, int32_t from, int32_t to);
// Drops nodes whose flag is set, keeping the order of the rest.
void erase_nodes(Graph& g, const std::vector<uint8_t>& remove);
// For a fusion pass: flags every node of `matched` in `remove` and empties it,
// then puts `fused` in slot `at` (one of `matched`) and unflags that slot.
// Emptying matters because the pass keeps scanning before erase_nodes():
// compute_uses() must not see the matched nodes as producers or consumers.
// `at` should be the matched node latest in the order, so every input of
// `fused` is produced before it.
void replace_matched(Graph& g, const std::vector<int32_t>& matched, int32_t at, Node fused,
                     std::vector<uint8_t>& remove);
// The driver the fusion passes share: fuse_at(g, i, remove) for every node i
// of type `root` that an earlier match has not absorbed, then the absorbed
// nodes erased (replace_matched keeps the node count until then).
template <class FuseAt>
void fuse_from_each(Graph& g, OpType root, FuseAt&& fuse_at) {
  std::vector<uint8_t> remove(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (remove[i] || g.nodes[i].op != root) continue;
    fuse_at(g, i, remove);
  }
  erase_nodes(g, remove);
}
// `base` if no tensor is named so, else base_1, base_2, ...
std::string unique_tensor_name(const Graph& g, const std::string& base);

// Stable topological sort (Kahn; original order breaks ties). InvalidModel
// naming the nodes involved when a cycle or an unproduced input exists.
Status topo_sort(Graph& g);

}  // namespace synet
