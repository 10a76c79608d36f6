// Builds small graphs by hand for runtime tests (planner, session, API).
#pragma once

#include <string>
#include <vector>

#include "graph.h"

namespace synet::testing {

class GraphBuilder {
 public:
  int32_t input(const std::string& name, const Shape& shape, DType dtype = DType::kFloat32) {
    int32_t t = g_.add_tensor(name, dtype, shape, TensorKind::kInput);
    g_.inputs.push_back(t);
    return t;
  }
  int32_t constant(const std::string& name, const Shape& shape, const std::vector<float>& values) {
    return g_.add_constant(name, DType::kFloat32, shape, values.data());
  }
  int32_t constant_i64(const std::string& name, const Shape& shape, const std::vector<int64_t>& values) {
    return g_.add_constant(name, DType::kInt64, shape, values.data());
  }
  // Adds a node with one output of the given dtype/shape.
  int32_t node(OpType op, const std::vector<int32_t>& inputs, const Shape& out_shape,
               DType out_dtype = DType::kFloat32) {
    const std::string name = std::string(op_type_name(op)) + "_" + std::to_string(g_.nodes.size());
    int32_t out = g_.add_tensor(name + "_out", out_dtype, out_shape, TensorKind::kIntermediate);
    Node n;
    n.name = name;
    n.op = op;
    n.inputs = inputs;
    n.outputs = {out};
    g_.nodes.push_back(std::move(n));
    return out;
  }
  Node& last_node() { return g_.nodes.back(); }
  void output(int32_t t) { g_.outputs.push_back(t); }
  Graph take() { return std::move(g_); }
  Graph& graph() { return g_; }

 private:
  Graph g_;
};

}  // namespace synet::testing
