// quantize_before_concat: a per-tensor QuantizeLinear that alone reads a
// Concat moves above it, and the graph's bytes do not change; a Concat read
// by anything else, or a per-channel quantizer, is left alone.
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "passes.h"
#include "quantize_concat.h"
#include "synet/synet.h"

namespace synet::calib {
namespace {

using test::make_node;

// a [1,3,2,5], b [1,2,2,5] -> Concat(axis 1) -> QuantizeLinear -> DequantizeLinear -> y.
// extra_reader: the concat is also an output of the graph (a second reader).
// channel_scale: the QuantizeLinear has a per-channel scale instead.
Graph concat_then_quantize(bool extra_reader, bool channel_scale) {
  Graph g;
  const int32_t a = g.add_tensor("a", DType::kFloat32, Shape{1, 3, 2, 5}, TensorKind::kInput);
  const int32_t b = g.add_tensor("b", DType::kFloat32, Shape{1, 2, 2, 5}, TensorKind::kInput);
  const int32_t c = g.add_tensor("c", DType::kFloat32, Shape{1, 5, 2, 5}, TensorKind::kIntermediate);
  const int32_t q = g.add_tensor("q", DType::kUint8, Shape{1, 5, 2, 5}, TensorKind::kIntermediate);
  const int32_t y = g.add_tensor("y", DType::kFloat32, Shape{1, 5, 2, 5}, TensorKind::kIntermediate);
  const float scale = 0.0137f;
  const std::vector<float> scales{0.01f, 0.02f, 0.03f, 0.04f, 0.05f};
  const uint8_t zp = 117;
  const std::vector<uint8_t> zps(5, zp);
  const int32_t s = channel_scale ? g.add_constant("s", DType::kFloat32, Shape{5}, scales.data())
                                  : g.add_constant("s", DType::kFloat32, Shape{}, &scale);
  const int32_t z = channel_scale ? g.add_constant("z", DType::kUint8, Shape{5}, zps.data())
                                  : g.add_constant("z", DType::kUint8, Shape{}, &zp);
  Node cat = make_node("cat", OpType::kConcat, {a, b}, {c});
  cat.set_attr_int("axis", 1);
  g.nodes.push_back(std::move(cat));
  Node qn = make_node("quant", OpType::kQuantizeLinear, {c, s, z}, {q});
  Node dq = make_node("dequant", OpType::kDequantizeLinear, {q, s, z}, {y});
  if (channel_scale) {
    qn.set_attr_int("axis", 1);
    dq.set_attr_int("axis", 1);
  }
  g.nodes.push_back(std::move(qn));
  g.nodes.push_back(std::move(dq));
  g.inputs = {a, b};
  g.outputs = {y};
  if (extra_reader) g.outputs.push_back(c);
  return g;
}

std::vector<float> run(const Graph& g, const std::vector<float>& a, const std::vector<float>& b) {
  const auto out = test::run_graph(g, {{"a", a}, {"b", b}}, {"y"});
  return out.empty() ? std::vector<float>{} : out[0];
}

TEST(QuantizeBeforeConcat, MovesAboveTheConcatAndKeepsTheBytes) {
  std::mt19937 rng(3);
  // Values past both clamps and on rounding ties of the scale.
  std::uniform_real_distribution<float> u(-3.f, 3.f);
  std::vector<float> a(30), b(20);
  for (auto& v : a) v = u(rng);
  for (auto& v : b) v = u(rng);
  a[0] = 0.0137f * 2.5f;
  b[0] = -0.0137f * 0.5f;
  const Graph before = concat_then_quantize(false, false);
  Graph after = before;
  EXPECT_EQ(quantize_before_concat(after), 1);
  ASSERT_TRUE(eliminate_dead_code(after).ok());  // the float concat is no longer written
  EXPECT_EQ(test::op_names(after), (std::vector<std::string>{"QuantizeLinear", "QuantizeLinear", "Concat", "DequantizeLinear"}));
  EXPECT_EQ(after.tensors[static_cast<size_t>(after.nodes[2].outputs[0])].dtype, DType::kUint8);
  const auto want = run(before, a, b), got = run(after, a, b);
  ASSERT_EQ(want.size(), 50u);
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(std::memcmp(want.data(), got.data(), want.size() * sizeof(float)), 0);
}

TEST(QuantizeBeforeConcat, LeavesOtherReadersAndPerChannelScalesAlone) {
  Graph shared = concat_then_quantize(true, false);
  EXPECT_EQ(quantize_before_concat(shared), 0);
  EXPECT_EQ(test::op_names(shared), (std::vector<std::string>{"Concat", "QuantizeLinear", "DequantizeLinear"}));
  Graph channel = concat_then_quantize(false, true);
  EXPECT_EQ(quantize_before_concat(channel), 0);
}

}  // namespace
}  // namespace synet::calib
