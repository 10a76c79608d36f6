// Hand-built Graphs for testing the importer's passes in isolation.
#pragma once

#include <string>
#include <vector>

#include "graph.h"

namespace synet::testing {

struct GraphMaker {
  Graph g;

  int32_t input(const std::string& name, Shape s) {
    int32_t t = g.add_tensor(name, DType::kFloat32, s, TensorKind::kInput);
    g.inputs.push_back(t);
    return t;
  }
  int32_t cst(const std::string& name, Shape s, std::vector<float> v) {
    return g.add_constant(name, DType::kFloat32, s, v.data());
  }
  int32_t scalar(const std::string& name, float v) { return cst(name, Shape{}, {v}); }
  // Adds a node with one float32 output of shape `s`; returns the output.
  int32_t node(OpType op, const std::string& name, std::vector<int32_t> ins, Shape s) {
    int32_t out = g.add_tensor(name + ".out", DType::kFloat32, s, TensorKind::kIntermediate);
    Node n;
    n.name = name;
    n.op = op;
    n.inputs = std::move(ins);
    n.outputs = {out};
    g.nodes.push_back(std::move(n));
    return out;
  }
  Node& last() { return g.nodes.back(); }
  void output(int32_t t) { g.outputs.push_back(t); }

  std::vector<OpType> ops() const {
    std::vector<OpType> r;
    for (const Node& n : g.nodes) r.push_back(n.op);
    return r;
  }
  // Every node input is a constant, an input or produced by an earlier node.
  bool ordered() const {
    std::vector<uint8_t> ok(g.tensors.size(), 0);
    for (size_t t = 0; t < g.tensors.size(); ++t) ok[t] = g.tensors[t].kind != TensorKind::kIntermediate;
    for (const Node& n : g.nodes) {
      for (int32_t t : n.inputs)
        if (t >= 0 && !ok[static_cast<size_t>(t)]) return false;
      for (int32_t t : n.outputs) ok[static_cast<size_t>(t)] = 1;
    }
    return true;
  }
};

}  // namespace synet::testing
