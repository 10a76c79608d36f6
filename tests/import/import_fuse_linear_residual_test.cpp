// pass_fuse_linear_residual: MatMul | Gemm (constant weights) -> [Reshape
// ...] -> Add(., R) becomes the layer with R as input 3, the Add gone and
// the Reshapes kept (the last one writing the Add's output). Through a
// deploy file, on the scalar and the best kernel set, the fused graph's
// output is bit for bit the graph imported without the pass
// (ImportOptions::fuse_linear_residual = false, what `synet calibrate`
// imports with), even when R is computed after the layer (the pass
// re-sorts). Adds it must leave alone stay.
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
using testing::node_ops;
using testing::randf;

constexpr int64_t kTokens = 9, kIn = 16, kOut = 24;

std::map<std::string, std::vector<float>> inputs() {
  return {{"x", randf(kTokens * kIn, 21)}, {"r_in", randf(kTokens * kOut, 22)}, {"w_in", randf(kIn * kOut, 23)}};
}

// The fused graph and the one imported without the pass agree bit for bit
// on `out` on the scalar and the best set.
void expect_same_as_unfused(OnnxBuilder& b, const Graph& fused, const std::string& out) {
  ImportOptions off;
  off.fuse_linear_residual = false;
  auto unfused = b.import(off);
  ASSERT_TRUE(unfused.ok()) << unfused.status().to_string();
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    const std::vector<float> want = testing::run_deployed(*unfused, inputs(), isa, out);
    const std::vector<float> got = testing::run_deployed(fused, inputs(), isa, out);
    ASSERT_EQ(got.size(), want.size());
    ASSERT_FALSE(got.empty());
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << out << " at " << i;
  }
}

TEST(FuseLinearResidual, MatMulWithBiasTakesTheAdd) {
  OnnxBuilder b;
  b.input("x", {1, kTokens, kIn});
  b.input("r_in", {1, kTokens, kOut});
  b.input("w_in", {kIn, kOut});  // read only so that every test feeds the same inputs
  b.init_f32("w", {kIn, kOut}, randf(kIn * kOut, 11));
  b.init_f32("bias", {kOut}, randf(kOut, 12));
  b.node("MatMul", {"x", "w"}, {"p"});
  b.node("Add", {"p", "bias"}, {"pb"});
  b.node("Relu", {"r_in"}, {"r"});
  b.node("Add", {"r", "pb"}, {"y"});  // residual on the left
  b.node("Relu", {"w_in"}, {"w_out"});
  b.output("y");
  b.output("w_out");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kRelu, OpType::kMatMul, OpType::kRelu}));
  const Node* mm = testing::find_node(*g, OpType::kMatMul);
  ASSERT_NE(mm, nullptr);
  ASSERT_EQ(mm->inputs.size(), 4u);
  EXPECT_EQ(g->tensors[static_cast<size_t>(mm->inputs[3])].name, "r");
  EXPECT_EQ(g->tensors[static_cast<size_t>(mm->outputs[0])].name, "y");
  EXPECT_TRUE(check_graph(*g).ok());
  expect_same_as_unfused(b, *g, "y");
}

// torch's MultiheadAttention out_proj: Gemm (transB) -> Reshape -> Reshape
// -> Add, with the residual's producer after the Gemm in the file.
TEST(FuseLinearResidual, GemmThroughReshapesAndAResidualComputedLater) {
  OnnxBuilder b;
  b.input("x", {kTokens, kIn});
  b.input("r_in", {1, kTokens, kOut});
  b.input("w_in", {kIn, kOut});
  b.init_f32("w", {kOut, kIn}, randf(kIn * kOut, 13));
  b.init_f32("c", {kOut}, randf(kOut, 14));
  b.init_i64("s1", {3}, {kTokens, 1, kOut});
  b.init_i64("s2", {3}, {1, kTokens, kOut});
  auto* gemm = b.node("Gemm", {"x", "w", "c"}, {"p"});
  OnnxBuilder::attr_i(gemm, "transB", 1);
  b.node("Reshape", {"p", "s1"}, {"p1"});
  b.node("Reshape", {"p1", "s2"}, {"p2"});
  b.node("Relu", {"r_in"}, {"r"});
  b.node("Add", {"p2", "r"}, {"y"});
  b.node("Relu", {"w_in"}, {"w_out"});
  b.output("y");
  b.output("w_out");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kRelu, OpType::kGemm, OpType::kReshape, OpType::kReshape,
                                               OpType::kRelu}));
  const Node* gm = testing::find_node(*g, OpType::kGemm);
  ASSERT_NE(gm, nullptr);
  ASSERT_EQ(gm->inputs.size(), 4u);
  EXPECT_EQ(g->tensors[static_cast<size_t>(gm->inputs[3])].name, "r");
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->nodes[3].outputs[0])].name, "y") << "the last Reshape writes y";
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->nodes[3].outputs[0])].shape, (Shape{1, kTokens, kOut}));
  EXPECT_TRUE(check_graph(*g).ok());
  expect_same_as_unfused(b, *g, "y");
}

TEST(FuseLinearResidual, KeepsAddsItCannotFuse) {
  struct Case {
    const char* what;
    bool weight_input;    // W a graph input, not a constant
    bool broadcast;       // the residual is [1, 1, N]
    bool product_output;  // the product is also a graph output
    bool reshape_reader;  // the Reshape's output has a second reader
  };
  const std::vector<Case> cases = {
      {"weights not constant", true, false, false, false},
      {"a broadcasting residual", false, true, false, false},
      {"the product is a graph output", false, false, true, false},
      {"a Reshape's output read twice", false, false, false, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    OnnxBuilder b;
    b.input("x", {kTokens, kIn});
    b.input("r_in", c.broadcast ? std::vector<int64_t>{1, 1, kOut} : std::vector<int64_t>{1, kTokens, kOut});
    if (c.weight_input) {
      b.input("w", {kIn, kOut});
    } else {
      b.init_f32("w", {kIn, kOut}, randf(kIn * kOut, 15));
    }
    b.init_i64("s", {3}, {1, kTokens, kOut});
    b.node("MatMul", {"x", "w"}, {"p"});
    b.node("Reshape", {"p", "s"}, {"p1"});
    b.node("Add", {"p1", "r_in"}, {"y"});
    b.output("y");
    if (c.product_output) b.output("p");
    if (c.reshape_reader) {
      b.node("Relu", {"p1"}, {"p1_relu"});
      b.output("p1_relu");
    }
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    EXPECT_NE(testing::find_node(*g, OpType::kAdd), nullptr);
    for (const Node& n : g->nodes) {
      if (n.op == OpType::kMatMul) {
        EXPECT_LE(n.inputs.size(), 3u);
      }
    }
  }

  // A Gemm whose C is computed (a full [M, N] residual already) keeps its Add.
  OnnxBuilder b;
  b.input("x", {kTokens, kIn});
  b.input("c", {kTokens, kOut});
  b.input("r_in", {kTokens, kOut});
  b.init_f32("w", {kIn, kOut}, randf(kIn * kOut, 16));
  b.node("Gemm", {"x", "w", "c"}, {"p"});
  b.node("Add", {"p", "r_in"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kGemm, OpType::kAdd}));
}

}  // namespace
}  // namespace synet
