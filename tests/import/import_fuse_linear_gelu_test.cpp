// pass_fuse_linear_gelu: MatMul (constant weights, optional bias) -> Gelu
// becomes one MatMul with activation = "gelu". Through a deploy file, on the
// scalar and the best kernel set, the fused graph's output is bit for bit
// the graph imported without the pass (ImportOptions::fuse_linear_gelu =
// false): the fused GEMM applies the Gelu op's own code to each finished
// row, once, after the last K block (K = 1100 takes two). Layers it must
// leave alone keep their Gelu, and a residual after the Gelu stays an Add.
#include <gtest/gtest.h>

#include <cmath>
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

// 9 tokens: a row past one 8-row tile; 52 outputs: a panel and an edge.
constexpr int64_t kTokens = 9, kOut = 52;

// Weights of about 1 / sqrt(K), so that the products land where GELU bends.
std::vector<float> weights(int64_t in, uint32_t seed) {
  std::vector<float> w = randf(static_cast<size_t>(in * kOut), seed);
  for (float& v : w) v *= 1.5f / std::sqrt(static_cast<float>(in));
  return w;
}

std::map<std::string, std::vector<float>> inputs(int64_t in, bool residual) {
  std::map<std::string, std::vector<float>> m{{"x", randf(static_cast<size_t>(kTokens * in), 31)}};
  if (residual) m["r"] = randf(kTokens * kOut, 32);
  return m;
}

// The exact GELU as torch exports it: x * (erf(x / sqrt 2) + 1) * 0.5.
void gelu_chain(OnnxBuilder& b, const std::string& x, const std::string& y) {
  b.scalar_f32("sqrt2", 1.4142135381698608f);
  b.scalar_f32("one", 1.f);
  b.scalar_f32("half", 0.5f);
  b.node("Div", {x, "sqrt2"}, {x + "_q"});
  b.node("Erf", {x + "_q"}, {x + "_e"});
  b.node("Add", {x + "_e", "one"}, {x + "_e1"});
  b.node("Mul", {x, x + "_e1"}, {x + "_xm"});
  b.node("Mul", {x + "_xm", "half"}, {y});
}

void expect_same_as_unfused(OnnxBuilder& b, const Graph& fused, int64_t in, bool residual = false) {
  ImportOptions off;
  off.fuse_linear_gelu = false;
  auto unfused = b.import(off);
  ASSERT_TRUE(unfused.ok()) << unfused.status().to_string();
  EXPECT_NE(testing::find_node(*unfused, OpType::kGelu), nullptr);
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    const std::vector<float> want = testing::run_deployed(*unfused, inputs(in, residual), isa, "y");
    const std::vector<float> got = testing::run_deployed(fused, inputs(in, residual), isa, "y");
    ASSERT_EQ(got.size(), want.size());
    ASSERT_FALSE(got.empty());
    for (size_t i = 0; i < got.size(); ++i) ASSERT_EQ(got[i], want[i]) << "y at " << i;
  }
}

TEST(FuseLinearGelu, MatMulWithBiasTakesTheGelu) {
  for (int64_t in : {16, 1100}) {
    SCOPED_TRACE(in);
    OnnxBuilder b;
    b.input("x", {1, kTokens, in});
    b.init_f32("w", {in, kOut}, weights(in, 11));
    b.init_f32("bias", {kOut}, randf(kOut, 12));
    b.node("MatMul", {"x", "w"}, {"p"});
    b.node("Add", {"p", "bias"}, {"pb"});
    gelu_chain(b, "pb", "y");
    b.output("y");
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    ASSERT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kMatMul}));
    const Node& mm = g->nodes[0];
    EXPECT_EQ(mm.attr_string("activation", ""), "gelu");
    EXPECT_EQ(mm.inputs.size(), 3u) << "the bias stays input 2";
    EXPECT_EQ(g->tensors[static_cast<size_t>(mm.outputs[0])].name, "y");
    EXPECT_TRUE(check_graph(*g).ok());
    expect_same_as_unfused(b, *g, in);
  }
}

// The residual after the Gelu is added to GELU's output, so it may not go
// into the fused layer's epilogue (which would add it before the GELU).
TEST(FuseLinearGelu, ResidualAfterTheGeluStaysAnAdd) {
  constexpr int64_t in = 24;
  OnnxBuilder b;
  b.input("x", {1, kTokens, in});
  b.input("r", {1, kTokens, kOut});
  b.init_f32("w", {in, kOut}, weights(in, 13));
  b.node("MatMul", {"x", "w"}, {"p"});
  gelu_chain(b, "p", "g");
  b.node("Add", {"g", "r"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), (std::vector<OpType>{OpType::kMatMul, OpType::kAdd}));
  EXPECT_EQ(g->nodes[0].attr_string("activation", ""), "gelu");
  EXPECT_EQ(g->nodes[0].inputs.size(), 2u);
  expect_same_as_unfused(b, *g, in, /*residual=*/true);
}

TEST(FuseLinearGelu, KeepsGelusItCannotFuse) {
  struct Case {
    const char* what;
    bool weight_input;    // W a graph input, not a constant
    bool product_output;  // the product is also a graph output
    bool second_reader;   // the product has another reader
  };
  const std::vector<Case> cases = {
      {"weights not constant", true, false, false},
      {"the product is a graph output", false, true, false},
      {"the product read twice", false, false, true},
  };
  constexpr int64_t in = 16;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    OnnxBuilder b;
    b.input("x", {kTokens, in});
    if (c.weight_input) {
      b.input("w", {in, kOut});
    } else {
      b.init_f32("w", {in, kOut}, weights(in, 15));
    }
    b.node("MatMul", {"x", "w"}, {"p"});
    gelu_chain(b, "p", "y");
    b.output("y");
    if (c.product_output) b.output("p");
    if (c.second_reader) {
      b.node("Relu", {"p"}, {"p_relu"});
      b.output("p_relu");
    }
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    EXPECT_NE(testing::find_node(*g, OpType::kGelu), nullptr);
    for (const Node& n : g->nodes) EXPECT_EQ(n.attr_string("activation", ""), "") << op_type_name(n.op);
  }
}

}  // namespace
}  // namespace synet
