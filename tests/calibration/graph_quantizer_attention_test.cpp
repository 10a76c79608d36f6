// graph_quantizer on the fused Attention op (opt-in INT8 scores): untouched
// by default; with int8_attention its Q and K need ranges, and it gets
// q_scale / q_zero_point from Q's uint8 parameters and a symmetric k_scale
// from K's range, with no Quantize / Dequantize nodes around it; --keep-fp32
// and mixed precision name it like a layer.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "graph_quantizer.h"

namespace synet::calib {
namespace {

using test::make_node;

struct AttnNet {
  Graph g;
  int32_t q = -1, k = -1, v = -1, y = -1;
};

// Y = Attention(Q, K, V) on [2 heads, 5 tokens, 8] with all three graph inputs.
AttnNet attention_net() {
  AttnNet n;
  n.q = n.g.add_tensor("q", DType::kFloat32, Shape{2, 5, 8}, TensorKind::kInput);
  n.k = n.g.add_tensor("k", DType::kFloat32, Shape{2, 5, 8}, TensorKind::kInput);
  n.v = n.g.add_tensor("v", DType::kFloat32, Shape{2, 5, 8}, TensorKind::kInput);
  n.y = n.g.add_tensor("y", DType::kFloat32, Shape{2, 5, 8}, TensorKind::kIntermediate);
  Node a = make_node("attn", OpType::kAttention, {n.q, n.k, n.v}, {n.y});
  a.set_attr_float("scale", 0.35f);
  n.g.nodes.push_back(std::move(a));
  n.g.inputs = {n.q, n.k, n.v};
  n.g.outputs = {n.y};
  return n;
}

TEST(GraphQuantizerAttention, OffByDefault) {
  AttnNet n = attention_net();
  EXPECT_TRUE(tensors_needing_ranges(n.g).empty());
  EXPECT_TRUE(quantizable_nodes(n.g).empty());
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, {}, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  ASSERT_EQ(q->nodes.size(), 1u);
  EXPECT_EQ(q->nodes[0].find_attr("q_scale"), nullptr);
  EXPECT_EQ(sum.quantized_attention, 0);
  EXPECT_TRUE(sum.fp32_attention.empty());
}

TEST(GraphQuantizerAttention, IntScoresFromTheQAndKRanges) {
  AttnNet n = attention_net();
  EXPECT_EQ(tensors_needing_ranges(n.g, {}, true), (std::vector<int32_t>{n.q, n.k}));
  EXPECT_EQ(quantizable_nodes(n.g, {}, true), (std::vector<std::string>{"attn"}));
  std::map<int32_t, QuantParams> ranges;
  ranges[n.q] = uint8_params(Range{-0.5f, 2.f});  // zero point 51, scale 2.5 / 255
  ranges[n.k] = uint8_params(Range{-3.f, 1.f});   // symmetric: 3 / 127
  QuantizeOptions opt;
  opt.int8_attention = true;
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, opt, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  ASSERT_EQ(q->nodes.size(), 1u);  // no Quantize / Dequantize: the op quantizes Q and K itself
  const Node& a = q->nodes[0];
  EXPECT_EQ(a.op, OpType::kAttention);
  EXPECT_EQ(a.inputs, (std::vector<int32_t>{n.q, n.k, n.v}));
  EXPECT_FLOAT_EQ(a.attr_float("scale", 0.f), 0.35f);
  EXPECT_FLOAT_EQ(a.attr_float("q_scale", 0.f), ranges[n.q].scale);
  EXPECT_EQ(a.attr_int("q_zero_point", -1), ranges[n.q].zero_point);
  // K's symmetric scale covers the range its uint8 parameters represent,
  // [-zp · s, (255 - zp) · s]: here the negative side, about 3 / 127.
  const QuantParams& pk = ranges[n.k];
  EXPECT_FLOAT_EQ(a.attr_float("k_scale", 0.f), static_cast<float>(pk.zero_point) * pk.scale / 127.f);
  EXPECT_NEAR(a.attr_float("k_scale", 0.f), 3.f / 127.f, 0.01f * 3.f / 127.f);
  EXPECT_EQ(sum.quantized_attention, 1);
  EXPECT_EQ(sum.quantize_nodes, 0);
}

TEST(GraphQuantizerAttention, KeptInFp32ByNameWithAReason) {
  AttnNet n = attention_net();
  QuantizeOptions opt;
  opt.int8_attention = true;
  opt.keep_fp32 = {"attn"};
  EXPECT_TRUE(tensors_needing_ranges(n.g, opt.keep_fp32, true).empty());
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, {}, opt, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(q->nodes[0].find_attr("q_scale"), nullptr);
  EXPECT_EQ(sum.fp32_attention, (std::vector<std::string>{"attn: kept in FP32 by request"}));
  opt.keep_fp32.clear();
  opt.sensitive = {"attn"};
  ASSERT_TRUE(quantize_graph(n.g, {}, opt, &sum).ok());
  EXPECT_EQ(sum.fp32_attention, (std::vector<std::string>{"attn: sensitive (mixed precision)"}));
}

TEST(GraphQuantizerAttention, MissingRangeIsAnError) {
  AttnNet n = attention_net();
  QuantizeOptions opt;
  opt.int8_attention = true;
  std::map<int32_t, QuantParams> ranges;
  ranges[n.q] = uint8_params(Range{0.f, 1.f});
  auto q = quantize_graph(n.g, ranges, opt);
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.status().to_string().find("'k'"), std::string::npos) << q.status().to_string();
}

}  // namespace
}  // namespace synet::calib
