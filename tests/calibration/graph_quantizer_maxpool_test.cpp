// graph_quantizer on Conv -> MaxPool -> Conv: the MaxPool joins the INT8
// island (uint8 in and out, the first QConv writes uint8, no float tensor or
// QuantizeLinear between them), its output uses its input's parameters, and
// the INT8 graph tracks the FP32 one. A MaxPool whose output a float op also
// reads stays FP32.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "graph_quantizer.h"
#include "quant_metrics.h"
#include "synet/synet.h"

namespace synet::calib {
namespace {

Node make_node(std::string name, OpType op, std::vector<int32_t> in, std::vector<int32_t> out) {
  Node n;
  n.name = std::move(name);
  n.op = op;
  n.inputs = std::move(in);
  n.outputs = std::move(out);
  return n;
}

std::vector<float> random_vec(size_t n, std::mt19937& rng, float lo, float hi) {
  std::uniform_real_distribution<float> u(lo, hi);
  std::vector<float> v(n);
  for (auto& e : v) e = u(rng);
  return v;
}

struct Net {
  Graph g;
  int32_t x = -1, h = -1, p = -1, y = -1;
};

// x [1,4,9,11] -> conv1 3x3 pad 1 + ReLU (8 ch) h -> MaxPool 3x3 s2 pad 1 p
// -> conv2 1x1 (6 ch) y; with `float_reader`, p is also a graph output.
Net stem(std::mt19937& rng, bool float_reader) {
  Net n;
  Graph& g = n.g;
  n.x = g.add_tensor("x", DType::kFloat32, Shape{1, 4, 9, 11}, TensorKind::kInput);
  const auto w1 = random_vec(8 * 4 * 9, rng, -0.4f, 0.4f), b1 = random_vec(8, rng, -0.1f, 0.1f);
  const auto w2 = random_vec(6 * 8, rng, -0.5f, 0.5f);
  const int32_t tw1 = g.add_constant("w1", DType::kFloat32, Shape{8, 4, 3, 3}, w1.data());
  const int32_t tb1 = g.add_constant("b1", DType::kFloat32, Shape{8}, b1.data());
  const int32_t tw2 = g.add_constant("w2", DType::kFloat32, Shape{6, 8, 1, 1}, w2.data());
  n.h = g.add_tensor("h", DType::kFloat32, Shape{1, 8, 9, 11}, TensorKind::kIntermediate);
  n.p = g.add_tensor("p", DType::kFloat32, Shape{1, 8, 5, 6}, TensorKind::kIntermediate);
  n.y = g.add_tensor("y", DType::kFloat32, Shape{1, 6, 5, 6}, TensorKind::kIntermediate);
  Node c1 = make_node("conv1", OpType::kConv, {n.x, tw1, tb1}, {n.h});
  c1.set_attr_ints("kernel_shape", {3, 3});
  c1.set_attr_ints("pads", {1, 1, 1, 1});
  c1.set_attr_string("activation", "relu");
  g.nodes.push_back(std::move(c1));
  Node mp = make_node("pool", OpType::kMaxPool, {n.h}, {n.p});
  mp.set_attr_ints("kernel_shape", {3, 3});
  mp.set_attr_ints("strides", {2, 2});
  mp.set_attr_ints("pads", {1, 1, 1, 1});
  g.nodes.push_back(std::move(mp));
  Node c2 = make_node("conv2", OpType::kConv, {n.p, tw2}, {n.y});
  c2.set_attr_ints("kernel_shape", {1, 1});
  g.nodes.push_back(std::move(c2));
  g.inputs = {n.x};
  g.outputs = {n.y};
  if (float_reader) g.outputs.push_back(n.p);
  return n;
}

std::vector<std::vector<float>> run(const Graph& g, const std::vector<float>& x, const std::vector<std::string>& names) {
  auto model = Model::from_graph(g);
  EXPECT_TRUE(model.ok()) << model.status().to_string();
  if (!model.ok()) return {};
  auto session = Session::create(*model, SessionOptions{});
  EXPECT_TRUE(session.ok()) << session.status().to_string();
  if (!session.ok()) return {};
  auto in = (*session)->input("x");
  EXPECT_TRUE(in.ok());
  std::memcpy(in->data<float>(), x.data(), x.size() * sizeof(float));
  EXPECT_TRUE((*session)->run().ok());
  std::vector<std::vector<float>> out;
  for (const std::string& name : names) {
    auto v = (*session)->output(name);
    EXPECT_TRUE(v.ok()) << name;
    if (!v.ok()) return {};
    out.emplace_back(v->data<float>(), v->data<float>() + v->numel());
  }
  return out;
}

std::map<int32_t, QuantParams> ranges_of(const Net& n, const std::vector<float>& x) {
  Graph obs = n.g;
  obs.outputs = {n.y, n.h, n.p};
  const auto r = run(obs, x, {"y", "h", "p"});
  auto range = [](const std::vector<float>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return Range{*lo, *hi};
  };
  std::map<int32_t, QuantParams> out;
  out[n.x] = uint8_params(range(x));
  out[n.y] = uint8_params(range(r[0]));
  out[n.h] = uint8_params(range(r[1]));
  out[n.p] = uint8_params(range(r[2]));
  return out;
}

std::vector<std::string> ops(const Graph& g) {
  std::vector<std::string> r;
  for (const Node& node : g.nodes) r.push_back(op_type_name(node.op));
  return r;
}

TEST(GraphQuantizerMaxPool, JoinsTheInt8IslandAndTracksFp32) {
  std::mt19937 rng(7);
  Net n = stem(rng, false);
  const auto x = random_vec(4 * 9 * 11, rng, -1.f, 1.f);
  const auto ranges = ranges_of(n, x);
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(ops(*q), (std::vector<std::string>{"QuantizeLinear", "QConv", "MaxPool", "QConv"}));
  EXPECT_EQ(sum.quantize_nodes, 1);
  EXPECT_EQ(sum.dequantize_nodes, 0);
  const Node& pool = q->nodes[2];
  EXPECT_EQ(q->tensors[static_cast<size_t>(pool.inputs[0])].dtype, DType::kUint8);
  EXPECT_EQ(q->tensors[static_cast<size_t>(pool.outputs[0])].dtype, DType::kUint8);
  // conv2 reads the pooled levels with conv1's output parameters.
  EXPECT_EQ(q->nodes[3].attr_int("x_zero_point", -1), ranges.at(n.h).zero_point);
  const auto want = run(n.g, x, {"y"}), got = run(*q, x, {"y"});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_GT(cosine_similarity(want[0], got[0]), 0.999);
}

TEST(GraphQuantizerMaxPool, StaysFloatWhenAFloatOpReadsItsOutput) {
  std::mt19937 rng(8);
  Net n = stem(rng, true);
  const auto x = random_vec(4 * 9 * 11, rng, -1.f, 1.f);
  auto q = quantize_graph(n.g, ranges_of(n, x), {}, nullptr);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(ops(*q), (std::vector<std::string>{"QuantizeLinear", "QConv", "MaxPool", "QuantizeLinear", "QConv"}));
  EXPECT_EQ(q->tensors[static_cast<size_t>(q->nodes[2].inputs[0])].dtype, DType::kFloat32);
}

}  // namespace
}  // namespace synet::calib
