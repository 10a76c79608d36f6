#include "graph_edit.h"

#include <queue>

#include "str_cat.h"

namespace synet {

int32_t TensorUses::sole_consumer(int32_t t) const {
  const auto& c = consumers[static_cast<size_t>(t)];
  if (c.size() != 1 || is_graph_output[static_cast<size_t>(t)]) return -1;
  return c[0];
}

size_t TensorUses::use_count(int32_t t) const {
  return consumers[static_cast<size_t>(t)].size() + is_graph_output[static_cast<size_t>(t)];
}

TensorUses compute_uses(const Graph& g) {
  TensorUses u;
  const size_t n = g.tensors.size();
  u.producer.assign(n, -1);
  u.consumers.assign(n, {});
  u.is_graph_output.assign(n, 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    for (int32_t t : g.nodes[i].inputs)
      if (t >= 0) u.consumers[static_cast<size_t>(t)].push_back(static_cast<int32_t>(i));
    for (int32_t t : g.nodes[i].outputs)
      if (t >= 0) u.producer[static_cast<size_t>(t)] = static_cast<int32_t>(i);
  }
  for (int32_t t : g.outputs) u.is_graph_output[static_cast<size_t>(t)] = 1;
  return u;
}

const TensorInfo& tensor(const Graph& g, int32_t t) { return g.tensors[static_cast<size_t>(t)]; }

bool constant_scalar(const Graph& g, int32_t t, double* value) {
  if (t < 0) return false;
  const TensorInfo& ti = tensor(g, t);
  if (!ti.is_constant() || ti.data == nullptr || ti.shape.numel() != 1) return false;
  switch (ti.dtype) {
    case DType::kFloat32: *value = *ti.as<float>(); return true;
    case DType::kInt64: *value = static_cast<double>(*ti.as<int64_t>()); return true;
    case DType::kInt32: *value = *ti.as<int32_t>(); return true;
    default: return false;
  }
}

bool is_const_f32(const Graph& g, int32_t t) {
  return t >= 0 && tensor(g, t).is_constant() && tensor(g, t).dtype == DType::kFloat32 && tensor(g, t).data;
}

void replace_reads(Graph& g, int32_t from, int32_t to) {
  for (Node& n : g.nodes)
    for (int32_t& t : n.inputs)
      if (t == from) t = to;
}

void erase_nodes(Graph& g, const std::vector<uint8_t>& remove) {
  size_t w = 0;
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (remove[i]) continue;
    if (w != i) g.nodes[w] = std::move(g.nodes[i]);
    ++w;
  }
  g.nodes.resize(w);
}

void replace_matched(Graph& g, const std::vector<int32_t>& matched, int32_t at, Node fused,
                     std::vector<uint8_t>& remove) {
  for (int32_t n : matched) {
    remove[static_cast<size_t>(n)] = 1;
    g.nodes[static_cast<size_t>(n)].inputs.clear();
    g.nodes[static_cast<size_t>(n)].outputs.clear();
  }
  remove[static_cast<size_t>(at)] = 0;
  g.nodes[static_cast<size_t>(at)] = std::move(fused);
}

std::string unique_tensor_name(const Graph& g, const std::string& base) {
  if (g.find_tensor(base) < 0) return base;
  for (int i = 1;; ++i) {
    std::string n = cat(base, "_", i);
    if (g.find_tensor(n) < 0) return n;
  }
}

Status topo_sort(Graph& g) {
  const size_t n = g.nodes.size();
  std::vector<int32_t> producer(g.tensors.size(), -1);
  for (size_t i = 0; i < n; ++i) {
    for (int32_t t : g.nodes[i].outputs) {
      if (t < 0 || static_cast<size_t>(t) >= g.tensors.size())
        return InvalidModel(cat("node '", g.nodes[i].name, "': output index ", t, " out of range"));
      if (producer[static_cast<size_t>(t)] >= 0)
        return InvalidModel(cat("tensor '", tensor(g, t).name, "' is produced by both node '",
                                g.nodes[static_cast<size_t>(producer[static_cast<size_t>(t)])].name, "' and node '",
                                g.nodes[i].name, "'"));
      producer[static_cast<size_t>(t)] = static_cast<int32_t>(i);
    }
  }
  std::vector<int32_t> pending(n, 0);
  std::vector<std::vector<int32_t>> dependents(n);
  bool sorted = true;
  for (size_t i = 0; i < n; ++i) {
    for (int32_t t : g.nodes[i].inputs) {
      if (t < 0) continue;
      if (static_cast<size_t>(t) >= g.tensors.size())
        return InvalidModel(cat("node '", g.nodes[i].name, "': input index ", t, " out of range"));
      int32_t p = producer[static_cast<size_t>(t)];
      if (p < 0) {
        if (tensor(g, t).kind == TensorKind::kIntermediate)
          return InvalidModel(cat("node '", g.nodes[i].name, "': input '", tensor(g, t).name,
                                  "' is not produced by any node"));
        continue;
      }
      if (static_cast<size_t>(p) >= i) sorted = false;
      ++pending[i];
      dependents[static_cast<size_t>(p)].push_back(static_cast<int32_t>(i));
    }
  }
  if (sorted) return {};
  // Min-heap on the original index keeps the sort stable.
  std::priority_queue<int32_t, std::vector<int32_t>, std::greater<>> ready;
  for (size_t i = 0; i < n; ++i)
    if (pending[i] == 0) ready.push(static_cast<int32_t>(i));
  std::vector<int32_t> order;
  order.reserve(n);
  while (!ready.empty()) {
    int32_t i = ready.top();
    ready.pop();
    order.push_back(i);
    for (int32_t d : dependents[static_cast<size_t>(i)])
      if (--pending[static_cast<size_t>(d)] == 0) ready.push(d);
  }
  if (order.size() != n) {
    std::string stuck;
    int shown = 0;
    for (size_t i = 0; i < n && shown < 5; ++i) {
      if (pending[i] > 0) {
        stuck += cat(shown ? ", " : "", "'", g.nodes[i].name, "'");
        ++shown;
      }
    }
    return InvalidModel(cat("the graph has a cycle; nodes involved include ", stuck));
  }
  std::vector<Node> nodes;
  nodes.reserve(n);
  for (int32_t i : order) nodes.push_back(std::move(g.nodes[static_cast<size_t>(i)]));
  g.nodes = std::move(nodes);
  return {};
}

}  // namespace synet
