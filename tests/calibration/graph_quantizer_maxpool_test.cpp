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

#include "calib_test_util.h"
#include "graph_quantizer.h"
#include "quant_metrics.h"
#include "synet/synet.h"

namespace synet::calib {
namespace {

using test::make_node;
using test::random_vec;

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
  return test::run_graph(g, {{"x", x}}, names);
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

TEST(GraphQuantizerMaxPool, JoinsTheInt8IslandAndTracksFp32) {
  std::mt19937 rng(7);
  Net n = stem(rng, false);
  const auto x = random_vec(4 * 9 * 11, rng, -1.f, 1.f);
  const auto ranges = ranges_of(n, x);
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(test::op_names(*q), (std::vector<std::string>{"QuantizeLinear", "QConv", "MaxPool", "QConv"}));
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
  EXPECT_EQ(test::op_names(*q), (std::vector<std::string>{"QuantizeLinear", "QConv", "MaxPool", "QuantizeLinear", "QConv"}));
  EXPECT_EQ(q->tensors[static_cast<size_t>(q->nodes[2].inputs[0])].dtype, DType::kFloat32);
}

}  // namespace
}  // namespace synet::calib
