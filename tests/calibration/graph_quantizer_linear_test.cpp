// graph_quantizer on linear layers: which MatMul / Gemm become QLinear, the
// reasons the others stay FP32, the fused bias Add, Gemm's transB, the
// QuantizeLinear / DequantizeLinear at the island edges, and the quantized
// graph run by the runtime against the FP32 one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "graph_quantizer.h"
#include "linear_match.h"
#include "quant_metrics.h"
#include "synet/synet.h"

namespace synet::calib {
namespace {

using test::make_node;
using test::random_vec;

struct Net {
  Graph g;
  int32_t x = -1, h = -1, hb = -1, y = -1;
};

// Two layers on X [10, 16] (10 tokens; Gemm needs 2-D):
//   h  = X · W1          (MatMul, W1 [16, 12])
//   hb = h + b1          (Add: the fused bias)
//   y  = hb · W2ᵀ + c2   (Gemm transB = 1, W2 [9, 12])
Net two_layers(std::mt19937& rng, float gemm_alpha = 1.f) {
  Net n;
  Graph& g = n.g;
  n.x = g.add_tensor("x", DType::kFloat32, Shape{10, 16}, TensorKind::kInput);
  const auto w1 = random_vec(16 * 12, rng, -0.5f, 0.5f), b1 = random_vec(12, rng, -0.2f, 0.2f);
  const auto w2 = random_vec(9 * 12, rng, -0.5f, 0.5f), c2 = random_vec(9, rng, -0.2f, 0.2f);
  const int32_t tw1 = g.add_constant("w1", DType::kFloat32, Shape{16, 12}, w1.data());
  const int32_t tb1 = g.add_constant("b1", DType::kFloat32, Shape{12}, b1.data());
  const int32_t tw2 = g.add_constant("w2", DType::kFloat32, Shape{9, 12}, w2.data());
  const int32_t tc2 = g.add_constant("c2", DType::kFloat32, Shape{9}, c2.data());
  n.h = g.add_tensor("h", DType::kFloat32, Shape{10, 12}, TensorKind::kIntermediate);
  n.hb = g.add_tensor("hb", DType::kFloat32, Shape{10, 12}, TensorKind::kIntermediate);
  n.y = g.add_tensor("y", DType::kFloat32, Shape{10, 9}, TensorKind::kIntermediate);
  g.nodes.push_back(make_node("fc1", OpType::kMatMul, {n.x, tw1}, {n.h}));
  g.nodes.push_back(make_node("fc1_bias", OpType::kAdd, {n.h, tb1}, {n.hb}));
  Node gemm = make_node("fc2", OpType::kGemm, {n.hb, tw2, tc2}, {n.y});
  gemm.set_attr_int("transB", 1);
  if (gemm_alpha != 1.f) gemm.set_attr_float("alpha", gemm_alpha);
  g.nodes.push_back(std::move(gemm));
  g.inputs = {n.x};
  g.outputs = {n.y};
  return n;
}

// Run g on x; every tensor named in `names` must be a graph output.
std::vector<std::vector<float>> run(const Graph& g, const std::vector<float>& x, const std::vector<std::string>& names) {
  return test::run_graph(g, {{"x", x}}, names);
}

Range range_of(const std::vector<float>& v) {
  const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
  return {*lo, *hi};
}

TEST(GraphQuantizerLinear, MatMulWithBiasAndGemmTransBBecomeQLinear) {
  std::mt19937 rng(5);
  Net n = two_layers(rng);
  const std::vector<int32_t> need = tensors_needing_ranges(n.g);
  // The MatMul's range is taken after the fused bias (hb, not h).
  EXPECT_EQ(need, (std::vector<int32_t>{n.x, n.hb, n.y}));
  EXPECT_EQ(quantizable_nodes(n.g), (std::vector<std::string>{"fc1", "fc2"}));

  // Ranges from the FP32 graph itself (hb exposed as an output).
  const auto x = random_vec(10 * 16, rng, -1.f, 1.f);
  Graph obs = n.g;
  obs.outputs.push_back(n.hb);
  const auto ref = run(obs, x, {"y", "hb"});
  ASSERT_EQ(ref.size(), 2u);
  std::map<int32_t, QuantParams> ranges;
  ranges[n.x] = uint8_params(range_of(x));
  ranges[n.hb] = uint8_params(range_of(ref[1]));
  ranges[n.y] = uint8_params(range_of(ref[0]));

  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(sum.quantized, 0);
  EXPECT_EQ(sum.quantized_linear, 2);
  EXPECT_TRUE(sum.fp32.empty());
  EXPECT_TRUE(sum.fp32_linear.empty());
  // One QuantizeLinear at the input; fc1 feeds fc2 in uint8; fc2 writes float.
  EXPECT_EQ(sum.quantize_nodes, 1);
  EXPECT_EQ(sum.dequantize_nodes, 0);
  std::vector<std::string> ops;
  for (const Node& node : q->nodes) ops.push_back(op_type_name(node.op));
  EXPECT_EQ(ops, (std::vector<std::string>{"QuantizeLinear", "QLinear", "QLinear"}));
  const Node& fc1 = q->nodes[1];
  EXPECT_EQ(q->tensors[static_cast<size_t>(fc1.inputs[1])].shape, (Shape{12, 16}));  // [F, K]: MatMul's W transposed
  EXPECT_EQ(q->tensors[static_cast<size_t>(fc1.outputs[0])].dtype, DType::kUint8);
  EXPECT_EQ(fc1.inputs.size(), 4u);  // the bias Add is fused
  EXPECT_EQ(q->nodes[2].attr_string("output", ""), "float32");

  // The quantized graph runs and tracks FP32: a transposition mistake in
  // either layer (transB, MatMul's [K, F]) would make this fail.
  const auto got = run(*q, x, {"y"});
  ASSERT_EQ(got.size(), 1u);
  EXPECT_GT(cosine_similarity(ref[0], got[0]), 0.999);
  double max_err = 0, max_ref = 0;
  for (size_t i = 0; i < got[0].size(); ++i) {
    max_err = std::max(max_err, double(std::fabs(got[0][i] - ref[0][i])));
    max_ref = std::max(max_ref, double(std::fabs(ref[0][i])));
  }
  EXPECT_LT(max_err, 0.05 * max_ref);
}

// The importer's fused form, MatMul(X, W, b) (fuse_matmul_bias), quantizes
// exactly as MatMul + Add does: the same QLinear, bias included.
TEST(GraphQuantizerLinear, MatMulWithFusedBiasInputIsTheSameQLinear) {
  std::mt19937 rng(5);
  Net n = two_layers(rng);
  Graph fused = n.g;
  fused.nodes[0].inputs.push_back(fused.nodes[1].inputs[1]);  // b1 into the MatMul
  fused.nodes[0].outputs[0] = n.hb;
  fused.nodes.erase(fused.nodes.begin() + 1);
  EXPECT_EQ(tensors_needing_ranges(fused), tensors_needing_ranges(n.g));
  std::map<int32_t, QuantParams> ranges;
  for (int32_t t : tensors_needing_ranges(n.g)) ranges[t] = uint8_params(Range{-1.f, 2.f});
  auto q_add = quantize_graph(n.g, ranges, {});
  auto q_fused = quantize_graph(fused, ranges, {});
  ASSERT_TRUE(q_add.ok() && q_fused.ok());
  ASSERT_EQ(q_fused->nodes.size(), q_add->nodes.size());
  const auto x = random_vec(10 * 16, rng, -1.f, 1.f);
  EXPECT_EQ(run(*q_fused, x, {"y"}), run(*q_add, x, {"y"}));
  // A bias that is not one value per feature keeps the layer in FP32.
  Graph bad = fused;
  const std::vector<float> rows(10, 1.f);
  bad.nodes[0].inputs[2] = bad.add_constant("rows", DType::kFloat32, Shape{10}, rows.data());
  EXPECT_EQ(linear_fp32_reason(bad, bad.nodes[0]), "bias is not a constant per-feature vector");
}

TEST(GraphQuantizerLinear, ReasonsForWhatStaysFp32) {
  std::mt19937 rng(6);
  {
    Net n = two_layers(rng, /*gemm_alpha=*/2.f);
    EXPECT_EQ(quantizable_nodes(n.g), (std::vector<std::string>{"fc1"}));
    std::map<int32_t, QuantParams> ranges;
    for (int32_t t : tensors_needing_ranges(n.g)) ranges[t] = uint8_params(Range{-1.f, 1.f});
    QuantizeSummary sum;
    auto q = quantize_graph(n.g, ranges, {}, &sum);
    ASSERT_TRUE(q.ok()) << q.status().to_string();
    EXPECT_EQ(sum.quantized_linear, 1);
    EXPECT_EQ(sum.fp32_linear, (std::vector<std::string>{"fc2: alpha != 1"}));
    EXPECT_EQ(sum.dequantize_nodes, 0);  // fc1 writes float for the FP32 Gemm
  }
  {
    Net n = two_layers(rng);
    QuantizeOptions opt;
    opt.keep_fp32 = {"fc2"};
    opt.sensitive = {"fc1"};
    QuantizeSummary sum;
    auto q = quantize_graph(n.g, {}, opt, &sum);  // nothing to quantize: no range needed
    ASSERT_TRUE(q.ok()) << q.status().to_string();
    EXPECT_EQ(sum.quantized_linear, 0);
    EXPECT_EQ(sum.fp32_linear,
              (std::vector<std::string>{"fc1: sensitive (mixed precision)", "fc2: kept in FP32 by request"}));
  }
  {
    // Second operand an activation (attention's Q·Kᵀ), and Gemm transA / beta.
    Graph g;
    const int32_t a = g.add_tensor("a", DType::kFloat32, Shape{4, 8}, TensorKind::kInput);
    const int32_t b = g.add_tensor("b", DType::kFloat32, Shape{8, 4}, TensorKind::kInput);
    const std::vector<float> w(32, 0.25f), c(4, 1.f);
    const int32_t tw = g.add_constant("w", DType::kFloat32, Shape{8, 4}, w.data());
    const int32_t tc = g.add_constant("c", DType::kFloat32, Shape{4}, c.data());
    const int32_t y0 = g.add_tensor("y0", DType::kFloat32, Shape{4, 4}, TensorKind::kIntermediate);
    const int32_t y1 = g.add_tensor("y1", DType::kFloat32, Shape{4, 4}, TensorKind::kIntermediate);
    const int32_t y2 = g.add_tensor("y2", DType::kFloat32, Shape{4, 4}, TensorKind::kIntermediate);
    g.nodes.push_back(make_node("qk", OpType::kMatMul, {a, b}, {y0}));
    Node ta = make_node("ta", OpType::kGemm, {b, tw}, {y1});
    ta.set_attr_int("transA", 1);
    g.nodes.push_back(std::move(ta));
    Node beta = make_node("beta", OpType::kGemm, {a, tw, tc}, {y2});
    beta.set_attr_float("beta", 0.5f);
    g.nodes.push_back(std::move(beta));
    g.inputs = {a, b};
    g.outputs = {y0, y1, y2};
    EXPECT_TRUE(quantizable_nodes(g).empty());
    EXPECT_TRUE(tensors_needing_ranges(g).empty());
    QuantizeSummary sum;
    auto q = quantize_graph(g, {}, {}, &sum);
    ASSERT_TRUE(q.ok()) << q.status().to_string();
    EXPECT_EQ(sum.fp32_linear, (std::vector<std::string>{"qk: second operand is not a constant 2-D weight",
                                                         "ta: transA = 1", "beta: beta != 1"}));
  }
}

// A MatMul with split outputs (what `synet convert` makes of a QKV
// projection cut by Slices) has no single-output QLinear: it stays FP32,
// with a reason that says how to quantize it, needs no range, and the
// graph still runs, giving the FP32 windows.
TEST(GraphQuantizerLinear, SplitOutputsStayFp32) {
  std::mt19937 rng(8);
  Graph g;
  const int32_t x = g.add_tensor("x", DType::kFloat32, Shape{10, 16}, TensorKind::kInput);
  const auto w = random_vec(16 * 12, rng, -0.5f, 0.5f);
  const int32_t tw = g.add_constant("w", DType::kFloat32, Shape{16, 12}, w.data());
  const int32_t q = g.add_tensor("q", DType::kFloat32, Shape{10, 4}, TensorKind::kIntermediate);
  const int32_t kv = g.add_tensor("kv", DType::kFloat32, Shape{10, 8}, TensorKind::kIntermediate);
  Node mm = make_node("qkv", OpType::kMatMul, {x, tw}, {q, kv});
  mm.set_attr_ints("split", {4, 8});
  g.nodes.push_back(std::move(mm));
  g.inputs = {x};
  g.outputs = {q, kv};
  EXPECT_TRUE(quantizable_nodes(g).empty());
  EXPECT_TRUE(tensors_needing_ranges(g).empty());
  QuantizeSummary sum;
  auto qg = quantize_graph(g, {}, {}, &sum);
  ASSERT_TRUE(qg.ok()) << qg.status().to_string();
  EXPECT_EQ(sum.quantized_linear, 0);
  ASSERT_EQ(sum.fp32_linear.size(), 1u);
  EXPECT_NE(sum.fp32_linear[0].find("qkv: split outputs"), std::string::npos) << sum.fp32_linear[0];
  EXPECT_NE(sum.fp32_linear[0].find("calibrate the .onnx file"), std::string::npos) << sum.fp32_linear[0];
  const auto xv = random_vec(10 * 16, rng, -1.f, 1.f);
  EXPECT_EQ(test::run_graph(*qg, {{"x", xv}}, {"q", "kv"}), test::run_graph(g, {{"x", xv}}, {"q", "kv"}));
}

// Likewise a MatMul with its residual Add fused (input 3): QLinear takes no
// float residual, so it stays FP32 with the same advice and runs as before.
TEST(GraphQuantizerLinear, FusedResidualStaysFp32) {
  std::mt19937 rng(9);
  Graph g;
  const int32_t x = g.add_tensor("x", DType::kFloat32, Shape{10, 16}, TensorKind::kInput);
  const int32_t r = g.add_tensor("r", DType::kFloat32, Shape{10, 12}, TensorKind::kInput);
  const auto w = random_vec(16 * 12, rng, -0.5f, 0.5f);
  const int32_t tw = g.add_constant("w", DType::kFloat32, Shape{16, 12}, w.data());
  const int32_t y = g.add_tensor("y", DType::kFloat32, Shape{10, 12}, TensorKind::kIntermediate);
  g.nodes.push_back(make_node("fc2", OpType::kMatMul, {x, tw, -1, r}, {y}));
  g.inputs = {x, r};
  g.outputs = {y};
  EXPECT_TRUE(quantizable_nodes(g).empty());
  QuantizeSummary sum;
  auto qg = quantize_graph(g, {}, {}, &sum);
  ASSERT_TRUE(qg.ok()) << qg.status().to_string();
  EXPECT_EQ(sum.quantized_linear, 0);
  ASSERT_EQ(sum.fp32_linear.size(), 1u);
  EXPECT_NE(sum.fp32_linear[0].find("fc2: residual fused"), std::string::npos) << sum.fp32_linear[0];
  EXPECT_NE(sum.fp32_linear[0].find("calibrate the .onnx file"), std::string::npos) << sum.fp32_linear[0];
  const auto xv = random_vec(10 * 16, rng, -1.f, 1.f), rv = random_vec(10 * 12, rng, -1.f, 1.f);
  EXPECT_EQ(test::run_graph(*qg, {{"x", xv}, {"r", rv}}, {"y"}), test::run_graph(g, {{"x", xv}, {"r", rv}}, {"y"}));
}

TEST(GraphQuantizerLinear, BiasAddStaysWhenSomethingElseReadsTheProduct) {
  std::mt19937 rng(7);
  Net n = two_layers(rng);
  n.g.outputs.push_back(n.h);  // h is now read by the graph output too
  const std::vector<int32_t> need = tensors_needing_ranges(n.g);
  EXPECT_NE(std::find(need.begin(), need.end(), n.h), need.end());
  std::map<int32_t, QuantParams> ranges;
  for (int32_t t : need) ranges[t] = uint8_params(Range{-1.f, 1.f});
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  bool has_add = false;
  for (const Node& node : q->nodes) has_add = has_add || node.op == OpType::kAdd;
  EXPECT_TRUE(has_add);
  EXPECT_EQ(sum.quantized_linear, 2);
}

}  // namespace
}  // namespace synet::calib
