#include "quantize_concat.h"

#include <string>
#include <vector>

#include "linear_match.h"

namespace synet::calib {

namespace {

bool scalar_constant(const Graph& g, int32_t t) {
  if (t < 0) return false;
  const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
  return ti.is_constant() && ti.shape.numel() == 1;
}

int find_producer(const Graph& g, int32_t t) {
  for (size_t i = 0; i < g.nodes.size(); ++i)
    for (int32_t o : g.nodes[i].outputs)
      if (o == t) return static_cast<int>(i);
  return -1;
}

bool is_graph_output(const Graph& g, int32_t t) {
  for (int32_t o : g.outputs)
    if (o == t) return true;
  return false;
}

// Rewrites the pattern at node qi if it is there.
bool rewrite_at(Graph& g, size_t qi) {
  const Node& qn = g.nodes[qi];
  if (qn.op != OpType::kQuantizeLinear || qn.inputs.size() != 3 || qn.outputs.size() != 1) return false;
  if (!scalar_constant(g, qn.inputs[1]) || !scalar_constant(g, qn.inputs[2])) return false;
  const int32_t joined = qn.inputs[0];
  const int ci = find_producer(g, joined);
  if (ci < 0 || g.nodes[static_cast<size_t>(ci)].op != OpType::kConcat) return false;
  if (count_readers(g)[static_cast<size_t>(joined)] != 1 || is_graph_output(g, joined)) return false;
  const std::vector<int32_t> inputs = g.nodes[static_cast<size_t>(ci)].inputs;
  for (int32_t in : inputs)
    if (in < 0 || g.tensors[static_cast<size_t>(in)].dtype != DType::kFloat32) return false;

  const int32_t scale = qn.inputs[1], zero_point = qn.inputs[2], out = qn.outputs[0];
  const std::string base = qn.name;
  std::vector<Node> parts;
  std::vector<int32_t> u8_inputs;
  for (size_t j = 0; j < inputs.size(); ++j) {
    const Shape shape = g.tensors[static_cast<size_t>(inputs[j])].shape;
    Node part;
    part.name = base + "_part" + std::to_string(j);
    part.op = OpType::kQuantizeLinear;
    const int32_t u8 = g.add_tensor(part.name, DType::kUint8, shape, TensorKind::kIntermediate);
    part.inputs = {inputs[j], scale, zero_point};
    part.outputs = {u8};
    parts.push_back(std::move(part));
    u8_inputs.push_back(u8);
  }
  Node& concat = g.nodes[static_cast<size_t>(ci)];
  concat.inputs = u8_inputs;
  concat.outputs = {out};
  // The old QuantizeLinear goes (its float input is no longer written); the
  // per-input ones go right before the Concat, hence after their inputs.
  g.nodes.erase(g.nodes.begin() + static_cast<std::ptrdiff_t>(qi));
  g.nodes.insert(g.nodes.begin() + ci, parts.begin(), parts.end());
  return true;
}

}  // namespace

int quantize_before_concat(Graph& g) {
  int rewritten = 0;
  for (size_t qi = 0; qi < g.nodes.size();) {
    if (rewrite_at(g, qi)) {
      ++rewritten;
      qi = 0;  // indices moved; quantized graphs have a few hundred nodes
    } else {
      ++qi;
    }
  }
  return rewritten;
}

}  // namespace synet::calib
