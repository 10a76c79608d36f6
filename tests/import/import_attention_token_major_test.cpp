// pass_attention_token_major: the head-split Transposes around an Attention
// go, and the node reads the operands in the Linear layers' layout
// (token_major = 1). The result must equal the unfused graph's (importer's
// constant folder, scalar kernels) and run in a Session on every kernel set;
// a Transpose something else reads, or a missing one, keeps the old form.
#include <gtest/gtest.h>

#include <map>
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

constexpr int64_t kH = 3, kS = 7, kSk = 150, kD = 8, kDv = 5;  // 150 keys: two key tiles

std::vector<float> folded(Graph g, const std::map<std::string, std::vector<float>>& in) {
  auto outs = testing::fold_with_inputs(std::move(g), in);
  return outs.empty() ? std::vector<float>{} : std::move(outs[0]);
}

// vit_b16's nn.MultiheadAttention: [S, H, D] operands (after the Slice and
// Reshape of the in-projection), each Transpose [1, 0, 2] to [H, S, D], K
// through [1, 2, 0] to Kᵀ, the output back through [1, 0, 2]. With
// `extra_reader` the transposed Q is also a graph output.
void vit_attention(OnnxBuilder& b, bool extra_reader = false, bool output_transpose = true) {
  b.input("q_lin", {kS, kH, kD});
  b.input("k_lin", {kSk, kH, kD});
  b.input("v_lin", {kSk, kH, kDv});
  b.scalar_f32("c", 8.f);
  OnnxBuilder::attr_ints(b.node("Transpose", {"q_lin"}, {"q"}), "perm", {1, 0, 2});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k_lin"}, {"kt"}), "perm", {1, 2, 0});
  OnnxBuilder::attr_ints(b.node("Transpose", {"v_lin"}, {"v"}), "perm", {1, 0, 2});
  b.node("Div", {"q", "c"}, {"qs"});
  b.node("MatMul", {"qs", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y_heads"});
  if (output_transpose) {
    OnnxBuilder::attr_ints(b.node("Transpose", {"y_heads"}, {"y"}), "perm", {1, 0, 2});
    b.output("y");
  } else {
    b.output("y_heads");
  }
  if (extra_reader) {
    b.node("Relu", {"q"}, {"q_relu"});
    b.output("q_relu");
  }
}

std::map<std::string, std::vector<float>> vit_inputs() {
  return {{"q_lin", randf(kS * kH * kD, 1)}, {"k_lin", randf(kSk * kH * kD, 2)}, {"v_lin", randf(kSk * kH * kDv, 3)}};
}

TEST(AttentionTokenMajor, VitHeadSplitTransposesAreDropped) {
  OnnxBuilder b;
  vit_attention(b);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  const Node& n = g->nodes[0];
  EXPECT_EQ(n.attr_int("token_major", 0), 1);
  EXPECT_EQ(n.attr_int("k_transposed", 0), 0);
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.inputs[0])].name, "q_lin");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.inputs[1])].name, "k_lin");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.inputs[2])].name, "v_lin");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.outputs[0])].shape, (Shape{kS, kH, kDv}));

  ImportOptions plain;
  plain.fuse = false;
  auto unfused = b.import(plain);
  ASSERT_TRUE(unfused.ok());
  const auto want = folded(std::move(*unfused), vit_inputs());
  const auto got = folded(std::move(*g), vit_inputs());
  ASSERT_EQ(got.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(got[i], want[i], 1e-5f) << "at " << i;

  auto again = b.import();
  ASSERT_TRUE(again.ok());
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    const std::vector<float> out = testing::run_deployed(*again, vit_inputs(), isa, "y");
    ASSERT_EQ(out.size(), want.size());
    for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(out[i], want[i], 1e-5f) << "at " << i;
  }
}

// PyTorch 2's SDPA on [B, S, H, D]: perm [0, 2, 1, 3] in and out.
TEST(AttentionTokenMajor, SdpaFourDimensionalLayout) {
  constexpr int64_t kB = 2;
  OnnxBuilder b;
  b.input("q_lin", {kB, kS, kH, kD});
  b.input("k_lin", {kB, kSk, kH, kD});
  b.input("v_lin", {kB, kSk, kH, kDv});
  OnnxBuilder::attr_ints(b.node("Transpose", {"q_lin"}, {"q"}), "perm", {0, 2, 1, 3});
  OnnxBuilder::attr_ints(b.node("Transpose", {"k_lin"}, {"kt"}), "perm", {0, 2, 3, 1});
  OnnxBuilder::attr_ints(b.node("Transpose", {"v_lin"}, {"v"}), "perm", {0, 2, 1, 3});
  b.node("MatMul", {"q", "kt"}, {"s"});
  OnnxBuilder::attr_i(b.node("Softmax", {"s"}, {"p"}), "axis", -1);
  b.node("MatMul", {"p", "v"}, {"y_heads"});
  OnnxBuilder::attr_ints(b.node("Transpose", {"y_heads"}, {"y"}), "perm", {0, 2, 1, 3});
  b.output("y");
  const std::map<std::string, std::vector<float>> in = {{"q_lin", randf(kB * kS * kH * kD, 4)},
                                                        {"k_lin", randf(kB * kSk * kH * kD, 5)},
                                                        {"v_lin", randf(kB * kSk * kH * kDv, 6)}};
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kAttention});
  EXPECT_EQ(g->nodes[0].attr_int("token_major", 0), 1);
  ImportOptions plain;
  plain.fuse = false;
  auto unfused = b.import(plain);
  ASSERT_TRUE(unfused.ok());
  const auto want = folded(std::move(*unfused), in);
  const std::vector<float> out = testing::run_deployed(*g, in, "", "y");
  ASSERT_EQ(out.size(), want.size());
  for (size_t i = 0; i < want.size(); ++i) ASSERT_NEAR(out[i], want[i], 1e-5f) << "at " << i;
}

TEST(AttentionTokenMajor, KeepsTransposesItCannotDrop) {
  {
    SCOPED_TRACE("transposed Q is read by something else");
    OnnxBuilder b;
    vit_attention(b, /*extra_reader=*/true);
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    const Node* att = find_node(*g, OpType::kAttention);
    ASSERT_NE(att, nullptr);
    EXPECT_EQ(att->attr_int("token_major", 0), 0);
  }
  {
    SCOPED_TRACE("no Transpose after the output");
    OnnxBuilder b;
    vit_attention(b, false, /*output_transpose=*/false);
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    const Node* att = find_node(*g, OpType::kAttention);
    ASSERT_NE(att, nullptr);
    EXPECT_EQ(att->attr_int("token_major", 0), 0);
  }
}

}  // namespace
}  // namespace synet
