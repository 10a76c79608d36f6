// pass_fuse_attention: the exported attention patterns become one Attention
// node whose output matches the unfused graph; patterns the op cannot take
// (extra readers, a non-last softmax axis, a broadcasting scale or operand)
// stay unfused. Outputs are computed by the importer's constant folder with
// every graph input bound as a constant (the scalar reference kernels).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "onnx_test_util.h"
#include "passes.h"
#include "synet/synet.h"

namespace synet {
namespace {

using testing::OnnxBuilder;
using testing::find_node;
using testing::node_ops;
using testing::randf;

// The folded graph's first output.
std::vector<float> run_graph(Graph g, const std::map<std::string, std::vector<float>>& inputs) {
  std::vector<std::vector<float>> outs = testing::fold_with_inputs(std::move(g), inputs);
  return outs.empty() ? std::vector<float>{} : std::move(outs[0]);
}

ImportOptions unfused() {
  ImportOptions o;
  o.fuse = false;
  return o;
}

void expect_same_outputs(const OnnxBuilder& b, const std::map<std::string, std::vector<float>>& in) {
  auto fused = b.import();
  auto plain = b.import(unfused());
  ASSERT_TRUE(fused.ok()) << fused.status().to_string();
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  const auto a = run_graph(std::move(*fused), in), c = run_graph(std::move(*plain), in);
  ASSERT_EQ(a.size(), c.size());
  ASSERT_FALSE(a.empty());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], c[i], 1e-5f) << "at " << i;
}

constexpr int64_t kB = 2, kH = 3, kS = 7, kSk = 9, kD = 8, kDv = 5;

// PyTorch 1.13 nn.MultiheadAttention style: Div(Q, sqrt(D)), K transposed by a
// Transpose over its last two axes, 4-D [B, H, S, D].
TEST(FuseAttention, DivOnQAndTransposedK) {
  OnnxBuilder b;
  b.input("q", {kB, kH, kS, kD});
  b.input("k", {kB, kH, kSk, kD});
  b.input("v", {kB, kH, kSk, kDv});
  b.scalar_f32("sqrt_d", std::sqrt(static_cast<float>(kD)));
  b.node("Div", {"q", "sqrt_d"}, {"qs"});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 1, 3, 2});
  b.node("MatMul", {"qs", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"}, "attn_out");
  b.output("y");

  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  const Node& n = g->nodes[0];
  EXPECT_FLOAT_EQ(n.attr_float("scale", 0.f), 1.f / std::sqrt(static_cast<float>(kD)));
  EXPECT_EQ(n.attr_int("k_transposed", 0), 0);
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.inputs[1])].name, "k");  // the Transpose is gone
  expect_same_outputs(b, {{"q", randf(kB * kH * kS * kD, 1)},
                          {"k", randf(kB * kH * kSk * kD, 2)},
                          {"v", randf(kB * kH * kSk * kDv, 3)}});
}

// What vit_b16 exports: K = Transpose(K.view(S, B·H, D), perm [1, 2, 0]); the
// Transpose stays, rewritten to [1, 0, 2] so it yields K, not Kᵀ.
TEST(FuseAttention, HeadSplitTransposeIsRewritten) {
  OnnxBuilder b;
  b.input("q", {kH, kS, kD});
  b.input("kr", {kSk, kH, kD});
  b.input("v", {kH, kSk, kDv});
  b.scalar_f32("c", 8.f);
  b.node("Div", {"q", "c"}, {"qs"});
  OnnxBuilder::attr_ints(b.node("Transpose", {"kr"}, {"kt"}, "k_split"), "perm", {1, 2, 0});
  b.node("MatMul", {"qs", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", 2);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");

  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kTranspose, OpType::kAttention}));
  EXPECT_EQ(g->nodes[0].attr_ints("perm"), (std::vector<int64_t>{1, 0, 2}));
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->nodes[0].outputs[0])].shape, (Shape{kH, kSk, kD}));
  EXPECT_EQ(g->nodes[1].attr_int("k_transposed", 0), 0);
  EXPECT_FLOAT_EQ(g->nodes[1].attr_float("scale", 0.f), 0.125f);
  expect_same_outputs(b, {{"q", randf(kH * kS * kD, 4)},
                          {"kr", randf(kSk * kH * kD, 5)},
                          {"v", randf(kH * kSk * kDv, 6)}});
}

// PyTorch 2 SDPA style: sqrt(scale) on Q and on Kᵀ (Mul, constant first on one).
TEST(FuseAttention, ScaleSplitOverBothOperands) {
  OnnxBuilder b;
  b.input("q", {kH, kS, kD});
  b.input("k", {kH, kSk, kD});
  b.input("v", {kH, kSk, kDv});
  b.scalar_f32("r", 0.6f);
  b.node("Mul", {"q", "r"}, {"qs"});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
  b.node("Mul", {"r", "kt"}, {"kts"});
  b.node("MatMul", {"qs", "kts"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");

  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  EXPECT_NEAR(g->nodes[0].attr_float("scale", 0.f), 0.36f, 1e-6f);
  expect_same_outputs(b, {{"q", randf(kH * kS * kD, 7)},
                          {"k", randf(kH * kSk * kD, 8)},
                          {"v", randf(kH * kSk * kDv, 9)}});
}

// Kᵀ given directly (no Transpose), the scale applied to the scores, opset 11
// Softmax over the last axis.
TEST(FuseAttention, PreTransposedKAndScaleAfterMatMul) {
  OnnxBuilder b(11);
  b.input("q", {kH, kS, kD});
  b.input("kt", {kH, kD, kSk});
  b.input("v", {kH, kSk, kDv});
  b.scalar_f32("c", 0.3f);
  b.node("MatMul", {"q", "kt"}, {"s"});
  b.node("Mul", {"s", "c"}, {"ss"});
  OnnxBuilder::attr_i(b.node("Softmax", {"ss"}, {"p"}), "axis", 2);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");

  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  EXPECT_EQ(g->nodes[0].attr_int("k_transposed", 0), 1);
  EXPECT_FLOAT_EQ(g->nodes[0].attr_float("scale", 0.f), 0.3f);
  expect_same_outputs(b, {{"q", randf(kH * kS * kD, 10)},
                          {"kt", randf(kH * kD * kSk, 11)},
                          {"v", randf(kH * kSk * kDv, 12)}});
}

// No scale at all, 2-D operands (one head, no batch dims).
TEST(FuseAttention, NoScaleTwoDimensional) {
  OnnxBuilder b;
  b.input("q", {kS, kD});
  b.input("k", {kSk, kD});
  b.input("v", {kSk, kDv});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {1, 0});
  b.node("MatMul", {"q", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", 1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  EXPECT_FLOAT_EQ(g->nodes[0].attr_float("scale", 0.f), 1.f);
  expect_same_outputs(b, {{"q", randf(kS * kD, 13)}, {"k", randf(kSk * kD, 14)}, {"v", randf(kSk * kDv, 15)}});
}

// A Transpose whose Kᵀ someone else also reads stays, and feeds Attention as
// Kᵀ (k_transposed = 1).
TEST(FuseAttention, SharedTransposeIsKeptAsKt) {
  OnnxBuilder b;
  b.input("q", {kH, kS, kD});
  b.input("k", {kH, kSk, kD});
  b.input("v", {kH, kSk, kDv});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
  b.node("MatMul", {"q", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.node("Relu", {"kt"}, {"kt_relu"});
  b.output("y");
  b.output("kt_relu");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  const Node* att = find_node(*g, OpType::kAttention);
  ASSERT_NE(att, nullptr);
  EXPECT_EQ(att->attr_int("k_transposed", 0), 1);
  EXPECT_NE(find_node(*g, OpType::kTranspose), nullptr);
}

struct Negative {
  const char* what;
  void (*build)(OnnxBuilder& b);
};

void base_inputs(OnnxBuilder& b) {
  b.input("q", {kH, kS, kD});
  b.input("k", {kH, kSk, kD});
  b.input("v", {kH, kSk, kDv});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
}

TEST(FuseAttention, LeavesPatternsItCannotTakeUnfused) {
  const Negative cases[] = {
      {"scores are also a graph output",
       [](OnnxBuilder& b) {
         base_inputs(b);
         b.node("MatMul", {"q", "kt"}, {"s"});
         OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
         b.node("MatMul", {"p", "v"}, {"y"});
         b.output("y");
         b.output("s");
       }},
      {"probabilities read twice",
       [](OnnxBuilder& b) {
         base_inputs(b);
         b.node("MatMul", {"q", "kt"}, {"s"});
         OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
         b.node("MatMul", {"p", "v"}, {"y"});
         b.node("Relu", {"p"}, {"pr"});
         b.output("y");
         b.output("pr");
       }},
      {"softmax over the query axis",
       [](OnnxBuilder& b) {
         base_inputs(b);
         b.node("MatMul", {"q", "kt"}, {"s"});
         OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", 1);
         b.node("MatMul", {"p", "v"}, {"y"});
         b.output("y");
       }},
      {"scalar constant that broadcasts the rank up",
       [](OnnxBuilder& b) {
         base_inputs(b);
         b.init_f32("c", {1, 1, 1, 1}, {0.5f});
         b.node("MatMul", {"q", "kt"}, {"s"});
         b.node("Mul", {"s", "c"}, {"ss"});
         OnnxBuilder::attr_i(b.node("Softmax", {"ss"}, {"p"}), "axis", -1);
         b.node("MatMul", {"p", "v"}, {"y"});
         b.output("y");
       }},
      {"V broadcast over heads",
       [](OnnxBuilder& b) {
         b.input("q", {kH, kS, kD});
         b.input("k", {kH, kSk, kD});
         b.input("v", {1, kSk, kDv});
         OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
         b.node("MatMul", {"q", "kt"}, {"s"});
         OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
         b.node("MatMul", {"p", "v"}, {"y"});
         b.output("y");
       }},
      {"probabilities as the second MatMul operand",
       [](OnnxBuilder& b) {
         b.input("q", {kH, kS, kD});
         b.input("k", {kH, kS, kD});
         b.input("v", {kH, kDv, kS});
         OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
         b.node("MatMul", {"q", "kt"}, {"s"});
         OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
         b.node("MatMul", {"v", "p"}, {"y"});
         b.output("y");
       }},
  };
  for (const Negative& c : cases) {
    SCOPED_TRACE(c.what);
    OnnxBuilder b;
    c.build(b);
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    EXPECT_EQ(find_node(*g, OpType::kAttention), nullptr);
    EXPECT_NE(find_node(*g, OpType::kSoftmax), nullptr);
  }
}

// A per-head scale is not a scalar: it stays a Mul in front of the Attention.
TEST(FuseAttention, PerHeadScaleStaysOutside) {
  OnnxBuilder b;
  base_inputs(b);
  b.init_f32("c", {kH, 1, 1}, {0.5f, 0.25f, 0.125f});
  b.node("Mul", {"q", "c"}, {"qs"});
  b.node("MatMul", {"qs", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kMul, OpType::kAttention}));
  EXPECT_FLOAT_EQ(g->nodes[1].attr_float("scale", 0.f), 1.f);
  expect_same_outputs(b, {{"q", randf(kH * kS * kD, 16)},
                          {"k", randf(kH * kSk * kD, 17)},
                          {"v", randf(kH * kSk * kDv, 18)}});
}

// The fused graph through a deploy file and a Session (so the kernel's
// scratch comes from the planned arena), on the scalar and the best kernel
// set, with 2 threads, against the unfused graph.
TEST(FuseAttention, DeployFileRunsInSessionOnEveryKernelSet) {
  constexpr int64_t h = 3, s = 150, d = 16, dv = 8;  // 150 keys: two key tiles
  OnnxBuilder b;
  b.input("q", {h, s, d});
  b.input("k", {h, s, d});
  b.input("v", {h, s, dv});
  b.scalar_f32("c", 4.f);
  b.node("Div", {"q", "c"}, {"qs"});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k"}, {"kt"}), "perm", {0, 2, 1});
  b.node("MatMul", {"qs", "kt"}, {"sc"});
  OnnxBuilder::attr_i(b.node("Softmax", {"sc"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");
  const std::map<std::string, std::vector<float>> in = {
      {"q", randf(h * s * d, 21)}, {"k", randf(h * s * d, 22)}, {"v", randf(h * s * dv, 23)}};
  auto plain = b.import(unfused());
  ASSERT_TRUE(plain.ok());
  const auto want = run_graph(std::move(*plain), in);

  auto fused = b.import();
  ASSERT_TRUE(fused.ok());
  ASSERT_EQ(node_ops(*fused), std::vector<OpType>{OpType::kAttention});
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    const std::vector<float> out = testing::run_deployed(*fused, in, isa, "y");
    ASSERT_EQ(out.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(out[i], want[i], 1e-5f) << "at " << i;
  }
}

// --no-fuse keeps the chain.
TEST(FuseAttention, NoFuseOptionKeepsTheChain) {
  OnnxBuilder b;
  base_inputs(b);
  b.node("MatMul", {"q", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y"});
  b.output("y");
  auto g = b.import(unfused());
  ASSERT_TRUE(g.ok());
  EXPECT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kTranspose, OpType::kMatMul, OpType::kSoftmax, OpType::kMatMul}));
}

}  // namespace
}  // namespace synet
