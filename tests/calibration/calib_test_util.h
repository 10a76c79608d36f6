// Shared by the quantizer tests: hand-built graph pieces, random data, and
// running a Graph through the runtime by tensor name.
#pragma once

#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "graph.h"
#include "synet/synet.h"

namespace synet::calib::test {

inline Node make_node(std::string name, OpType op, std::vector<int32_t> in, std::vector<int32_t> out) {
  Node n;
  n.name = std::move(name);
  n.op = op;
  n.inputs = std::move(in);
  n.outputs = std::move(out);
  return n;
}

inline std::vector<float> random_vec(size_t n, std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& e : v) e = u(rng);
  return v;
}

inline std::vector<std::string> op_names(const Graph& g) {
  std::vector<std::string> r;
  for (const Node& n : g.nodes) r.push_back(op_type_name(n.op));
  return r;
}

// Runs g with float inputs by name; returns the named outputs (each must be
// a graph output), or nothing after a failed expectation.
inline std::vector<std::vector<float>> run_graph(const Graph& g,
                                                 const std::vector<std::pair<std::string, std::vector<float>>>& inputs,
                                                 const std::vector<std::string>& outputs) {
  auto model = Model::from_graph(g);
  EXPECT_TRUE(model.ok()) << model.status().to_string();
  if (!model.ok()) return {};
  auto session = Session::create(*model, SessionOptions{});
  EXPECT_TRUE(session.ok()) << session.status().to_string();
  if (!session.ok()) return {};
  for (const auto& [name, data] : inputs) {
    auto in = (*session)->input(name);
    EXPECT_TRUE(in.ok()) << name;
    if (!in.ok()) return {};
    std::memcpy(in->data<float>(), data.data(), data.size() * sizeof(float));
  }
  EXPECT_TRUE((*session)->run().ok());
  std::vector<std::vector<float>> out;
  for (const std::string& name : outputs) {
    auto v = (*session)->output(name);
    EXPECT_TRUE(v.ok()) << name;
    if (!v.ok()) return {};
    out.emplace_back(v->data<float>(), v->data<float>() + v->numel());
  }
  return out;
}

}  // namespace synet::calib::test
