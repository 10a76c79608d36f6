// pass_split_linear_outputs: a MatMul (constant weight, its bias fused) read
// only by Slices that cut its columns into windows becomes one MatMul with
// `split` outputs, the Slices gone; its outputs must equal the unfused
// graph's (importer's constant folder, scalar kernels) through a deploy
// file on every kernel set. Cuts that leave a gap, overlap, step, take
// another axis, or share the product with another reader keep the Slices;
// ImportOptions::split_linear_outputs = false (what `synet calibrate`
// imports with) keeps them too.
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

// 40-wide windows are no set's whole panels: the kernel copies them out of
// the product (tests/kernels/matmul_split_test.cpp has the tile stores).
constexpr int64_t kTokens = 9, kIn = 16, kOut = 3 * 40;

struct Cut {
  int64_t start, end, axis, step;
};

// x [kTokens, 1, kIn] · w [kIn, kOut] + b, then one Slice per cut, each
// output a graph output (q0, q1, ...). `extra_reader` also reads the product.
void linear_then_slices(OnnxBuilder& b, const std::vector<Cut>& cuts, bool extra_reader = false) {
  b.input("x", {kTokens, 1, kIn});
  b.init_f32("w", {kIn, kOut}, randf(kIn * kOut, 11));
  b.init_f32("bias", {kOut}, randf(kOut, 12));
  b.node("MatMul", {"x", "w"}, {"p"});
  b.node("Add", {"p", "bias"}, {"y"});
  for (size_t i = 0; i < cuts.size(); ++i) {
    const std::string s = std::to_string(i);
    b.init_i64("st" + s, {1}, {cuts[i].start});
    b.init_i64("en" + s, {1}, {cuts[i].end});
    b.init_i64("ax" + s, {1}, {cuts[i].axis});
    b.init_i64("sp" + s, {1}, {cuts[i].step});
    b.node("Slice", {"y", "st" + s, "en" + s, "ax" + s, "sp" + s}, {"q" + s});
    b.output("q" + s);
  }
  if (extra_reader) {
    b.node("Relu", {"y"}, {"y_relu"});
    b.output("y_relu");
  }
}

std::map<std::string, std::vector<float>> inputs() { return {{"x", randf(kTokens * kIn, 13)}}; }

TEST(SplitLinearOutputs, QkvSlicesBecomeSplitOutputs) {
  // Out of order, the middle one with a negative start, the last one past the end.
  const std::vector<Cut> cuts = {{40, 80, -1, 1}, {-120, 40, 2, 1}, {80, 1000, 2, 1}};
  OnnxBuilder b;
  linear_then_slices(b, cuts);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(node_ops(*g), std::vector<OpType>{OpType::kMatMul});
  const Node& n = g->nodes[0];
  EXPECT_EQ(n.attr_ints("split"), (std::vector<int64_t>{40, 40, 40}));
  ASSERT_EQ(n.inputs.size(), 3u) << "the bias rides along";
  ASSERT_EQ(n.outputs.size(), 3u);
  // Window order: q1 (columns 0-39), q0, q2.
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.outputs[0])].name, "q1");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.outputs[1])].name, "q0");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.outputs[2])].name, "q2");
  EXPECT_EQ(g->tensors[static_cast<size_t>(n.outputs[2])].shape, (Shape{kTokens, 1, 40}));
  EXPECT_TRUE(check_graph(*g).ok());

  ImportOptions plain;
  plain.fuse = false;
  auto unfused = b.import(plain);
  ASSERT_TRUE(unfused.ok());
  const auto want = testing::fold_with_inputs(std::move(*unfused), inputs());
  ASSERT_EQ(want.size(), 3u);
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    for (size_t i = 0; i < 3; ++i) {
      const std::vector<float> out = testing::run_deployed(*g, inputs(), isa, "q" + std::to_string(i));
      ASSERT_EQ(out.size(), want[i].size());
      for (size_t j = 0; j < out.size(); ++j) ASSERT_NEAR(out[j], want[i][j], 1e-5f) << "q" << i << " at " << j;
    }
  }

  ImportOptions single;
  single.split_linear_outputs = false;
  auto kept = b.import(single);
  ASSERT_TRUE(kept.ok());
  EXPECT_EQ(node_ops(*kept), (std::vector<OpType>{OpType::kMatMul, OpType::kSlice, OpType::kSlice, OpType::kSlice}));
}

TEST(SplitLinearOutputs, KeepsSlicesItCannotFold) {
  struct Case {
    const char* what;
    std::vector<Cut> cuts;
    bool extra_reader;
  };
  const std::vector<Case> cases = {
      {"a gap", {{0, 40, -1, 1}, {41, 120, -1, 1}}, false},
      {"an overlap", {{0, 41, -1, 1}, {40, 120, -1, 1}}, false},
      {"columns left over", {{0, 40, -1, 1}, {40, 80, -1, 1}}, false},
      {"a step of 2", {{0, 120, -1, 2}, {1, 120, -1, 2}}, false},
      {"another axis", {{0, 4, 0, 1}, {4, 9, 0, 1}}, false},
      {"one window", {{0, 120, -1, 1}}, false},
      {"another reader of the product", {{0, 60, -1, 1}, {60, 120, -1, 1}}, true},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    OnnxBuilder b;
    linear_then_slices(b, c.cuts, c.extra_reader);
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    int slices = 0;
    for (const Node& n : g->nodes) {
      slices += n.op == OpType::kSlice;
      if (n.op == OpType::kMatMul) {
        EXPECT_EQ(n.outputs.size(), 1u);
      }
    }
    EXPECT_EQ(slices, static_cast<int>(c.cuts.size()));
  }
}

}  // namespace
}  // namespace synet
