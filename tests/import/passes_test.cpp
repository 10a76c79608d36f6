#include <gtest/gtest.h>

#include <cmath>

#include "graph_test_util.h"
#include "onnx_test_util.h"
#include "passes.h"

namespace synet {
namespace {

using testing::GraphMaker;
using testing::ops_available;

const TensorInfo& T(const Graph& g, int32_t t) { return g.tensors[static_cast<size_t>(t)]; }

TEST(FoldBatchNorm, FoldsIntoConvInDoublePrecision) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 1, 2, 2});
  int32_t w = m.cst("w", Shape{2, 1, 1, 1}, {2.f, 3.f});
  int32_t b = m.cst("b", Shape{2}, {1.f, -1.f});
  int32_t c = m.node(OpType::kConv, "conv", {x, w, b}, Shape{1, 2, 2, 2});
  int32_t s = m.cst("s", Shape{2}, {1.f, 2.f});
  int32_t beta = m.cst("beta", Shape{2}, {0.5f, 0.f});
  int32_t mean = m.cst("mean", Shape{2}, {1.f, 0.f});
  int32_t var = m.cst("var", Shape{2}, {3.f, 0.f});
  int32_t y = m.node(OpType::kBatchNormalization, "bn", {c, s, beta, mean, var}, Shape{1, 2, 2, 2});
  m.last().set_attr_float("epsilon", 1.f);
  m.output(y);
  ASSERT_TRUE(fold_batchnorm(m.g).ok());
  ASSERT_EQ(m.ops(), std::vector<OpType>{OpType::kConv});
  const Node& conv = m.g.nodes[0];
  EXPECT_EQ(conv.outputs[0], y);
  const float* nw = T(m.g, conv.inputs[1]).as<float>();
  const float* nb = T(m.g, conv.inputs[2]).as<float>();
  // channel 0: s/sqrt(v+eps) = 1/2; channel 1: 2/1 = 2
  EXPECT_FLOAT_EQ(nw[0], 1.f);
  EXPECT_FLOAT_EQ(nw[1], 6.f);
  EXPECT_FLOAT_EQ(nb[0], (1.f - 1.f) * 0.5f + 0.5f);
  EXPECT_FLOAT_EQ(nb[1], (-1.f - 0.f) * 2.f + 0.f);
  // The original weights are untouched (they could be shared).
  EXPECT_EQ(T(m.g, w).as<float>()[0], 2.f);
  ASSERT_TRUE(eliminate_dead_code(m.g).ok());
  if (ops_available({OpType::kConv})) {
    EXPECT_TRUE(check_graph(m.g).ok()) << check_graph(m.g).to_string();
  }
}

TEST(FoldBatchNorm, ConvWithoutBiasAndSharedOutput) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 1, 1, 1});
  int32_t w = m.cst("w", Shape{1, 1, 1, 1}, {4.f});
  int32_t c = m.node(OpType::kConv, "conv", {x, w}, Shape{1, 1, 1, 1});
  int32_t one = m.cst("one", Shape{1}, {1.f});
  int32_t zero = m.cst("zero", Shape{1}, {0.f});
  int32_t y = m.node(OpType::kBatchNormalization, "bn", {c, one, zero, zero, one}, Shape{1, 1, 1, 1});
  m.output(y);
  ASSERT_TRUE(fold_batchnorm(m.g).ok());
  EXPECT_EQ(m.g.nodes.size(), 1u);
  EXPECT_EQ(m.g.nodes[0].inputs.size(), 3u);

  GraphMaker shared;
  x = shared.input("x", Shape{1, 1, 1, 1});
  w = shared.cst("w", Shape{1, 1, 1, 1}, {4.f});
  c = shared.node(OpType::kConv, "conv", {x, w}, Shape{1, 1, 1, 1});
  one = shared.cst("one", Shape{1}, {1.f});
  zero = shared.cst("zero", Shape{1}, {0.f});
  y = shared.node(OpType::kBatchNormalization, "bn", {c, one, zero, zero, one}, Shape{1, 1, 1, 1});
  shared.output(y);
  shared.output(c);  // Conv output also needed: BN must stay
  ASSERT_TRUE(fold_batchnorm(shared.g).ok());
  EXPECT_EQ(shared.ops(), (std::vector<OpType>{OpType::kConv, OpType::kBatchNormalization}));
}

TEST(FuseConv, ConvAddReluWithLateResidual) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 2, 3, 3});
  int32_t w = m.cst("w", Shape{2, 2, 1, 1}, {1, 0, 0, 1});
  int32_t c = m.node(OpType::kConv, "conv", {x, w}, Shape{1, 2, 3, 3});
  // The residual is computed after the Conv in node order.
  int32_t r = m.node(OpType::kSigmoid, "side", {x}, Shape{1, 2, 3, 3});
  int32_t a = m.node(OpType::kAdd, "add", {r, c}, Shape{1, 2, 3, 3});
  int32_t y = m.node(OpType::kRelu, "relu", {a}, Shape{1, 2, 3, 3});
  m.output(y);
  ASSERT_TRUE(fuse_conv_activation(m.g).ok());
  ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kSigmoid, OpType::kConv}));
  const Node& conv = m.g.nodes[1];
  ASSERT_EQ(conv.inputs.size(), 4u);
  EXPECT_EQ(conv.inputs[2], -1);
  EXPECT_EQ(conv.inputs[3], r);
  EXPECT_EQ(conv.attr_string("activation", ""), "relu");
  EXPECT_EQ(conv.outputs[0], y);
  EXPECT_TRUE(m.ordered());
  ASSERT_TRUE(eliminate_dead_code(m.g).ok());
  if (ops_available({OpType::kConv, OpType::kSigmoid})) {
    Status s = check_graph(m.g);
    EXPECT_TRUE(s.ok()) << s.to_string();
  }
}

TEST(FuseConv, ClipAndHardSwishAndNoFuseCases) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 1, 2, 2});
  int32_t w = m.cst("w", Shape{1, 1, 1, 1}, {1});
  int32_t c1 = m.node(OpType::kConv, "conv1", {x, w}, Shape{1, 1, 2, 2});
  int32_t lo = m.scalar("lo", 0.f);
  int32_t hi = m.scalar("hi", 6.f);
  int32_t y1 = m.node(OpType::kClip, "clip", {c1, lo, hi}, Shape{1, 1, 2, 2});
  int32_t c2 = m.node(OpType::kConv, "conv2", {y1, w}, Shape{1, 1, 2, 2});
  int32_t y2 = m.node(OpType::kHardSwish, "hs", {c2}, Shape{1, 1, 2, 2});
  // Conv output that is also a graph output must stay materialised.
  int32_t c3 = m.node(OpType::kConv, "conv3", {y2, w}, Shape{1, 1, 2, 2});
  int32_t y3 = m.node(OpType::kRelu, "relu3", {c3}, Shape{1, 1, 2, 2});
  // Broadcasting residual: no fusion.
  int32_t c4 = m.node(OpType::kConv, "conv4", {y3, w}, Shape{1, 1, 2, 2});
  int32_t bias = m.cst("bias", Shape{1, 1, 1, 1}, {1});
  int32_t y4 = m.node(OpType::kAdd, "add4", {c4, bias}, Shape{1, 1, 2, 2});
  m.output(c3);
  m.output(y4);
  ASSERT_TRUE(fuse_conv_activation(m.g).ok());
  ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kConv, OpType::kConv, OpType::kConv, OpType::kRelu, OpType::kConv,
                                          OpType::kAdd}));
  EXPECT_EQ(m.g.nodes[0].attr_string("activation", ""), "clip");
  EXPECT_EQ(m.g.nodes[0].attr_float("clip_min", -1), 0.f);
  EXPECT_EQ(m.g.nodes[0].attr_float("clip_max", -1), 6.f);
  EXPECT_EQ(m.g.nodes[0].outputs[0], y1);
  EXPECT_EQ(m.g.nodes[1].attr_string("activation", ""), "hardswish");
  EXPECT_EQ(m.g.nodes[2].find_attr("activation"), nullptr);
  EXPECT_EQ(m.g.nodes[4].inputs.size(), 2u);
}

// MatMul(X, W) + Add(b) -> MatMul(X, W, b), the bias as [N] (a [1, N] one
// is re-made as [N]), on either side of the Add; and the cases that must stay.
TEST(FuseMatMulBias, BiasOnEitherSideIntoTheMatMul) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 3, 4});
  int32_t w = m.cst("w", Shape{4, 2}, {1, 2, 3, 4, 5, 6, 7, 8});
  int32_t p1 = m.node(OpType::kMatMul, "mm1", {x, w}, Shape{1, 3, 2});
  int32_t y1 = m.node(OpType::kAdd, "add1", {p1, m.cst("b1", Shape{2}, {0.5f, -1.f})}, Shape{1, 3, 2});
  int32_t w2 = m.cst("w2", Shape{2, 2}, {1, 0, 0, 1});
  int32_t p2 = m.node(OpType::kMatMul, "mm2", {y1, w2}, Shape{1, 3, 2});
  int32_t b2 = m.cst("b2", Shape{1, 2}, {3.f, 4.f});
  int32_t y2 = m.node(OpType::kAdd, "add2", {b2, p2}, Shape{1, 3, 2});
  m.output(y2);
  ASSERT_TRUE(fuse_matmul_bias(m.g).ok());
  ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kMatMul, OpType::kMatMul}));
  const Node& f1 = m.g.nodes[0];
  ASSERT_EQ(f1.inputs.size(), 3u);
  EXPECT_EQ(m.g.tensors[static_cast<size_t>(f1.inputs[2])].name, "b1");
  EXPECT_EQ(f1.outputs[0], y1);
  const Node& f2 = m.g.nodes[1];
  ASSERT_EQ(f2.inputs.size(), 3u);
  const TensorInfo& bias2 = m.g.tensors[static_cast<size_t>(f2.inputs[2])];
  EXPECT_EQ(bias2.shape, (Shape{2}));
  EXPECT_EQ(bias2.as<float>()[0], 3.f);
  EXPECT_EQ(bias2.as<float>()[1], 4.f);
  EXPECT_EQ(f2.outputs[0], y2);
  EXPECT_TRUE(m.ordered());
  ASSERT_TRUE(eliminate_dead_code(m.g).ok());
  if (ops_available({OpType::kMatMul})) {
    Status st = check_graph(m.g);
    EXPECT_TRUE(st.ok()) << st.to_string();
  }
}

TEST(FuseMatMulBias, LeavesWhatIsNotABiasAlone) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{3, 4});
  int32_t w = m.cst("w", Shape{4, 2}, {1, 2, 3, 4, 5, 6, 7, 8});
  // Product also a graph output: it must stay materialised.
  int32_t p1 = m.node(OpType::kMatMul, "mm1", {x, w}, Shape{3, 2});
  int32_t y1 = m.node(OpType::kAdd, "add1", {p1, m.cst("b1", Shape{2}, {1, 1})}, Shape{3, 2});
  // A per-row (not per-feature) constant.
  int32_t p2 = m.node(OpType::kMatMul, "mm2", {x, w}, Shape{3, 2});
  int32_t y2 = m.node(OpType::kAdd, "add2", {p2, m.cst("rows", Shape{3, 1}, {1, 2, 3})}, Shape{3, 2});
  // An activation, not a constant.
  int32_t p3 = m.node(OpType::kMatMul, "mm3", {x, w}, Shape{3, 2});
  int32_t y3 = m.node(OpType::kAdd, "add3", {p3, y2}, Shape{3, 2});
  // A weight that is not constant.
  int32_t wx = m.input("wx", Shape{4, 2});
  int32_t p4 = m.node(OpType::kMatMul, "mm4", {x, wx}, Shape{3, 2});
  int32_t y4 = m.node(OpType::kAdd, "add4", {p4, m.cst("b4", Shape{2}, {1, 1})}, Shape{3, 2});
  for (int32_t t : {p1, y1, y3, y4}) m.output(t);
  ASSERT_TRUE(fuse_matmul_bias(m.g).ok());
  EXPECT_EQ(m.g.nodes.size(), 8u);
  for (const Node& n : m.g.nodes)
    if (n.op == OpType::kMatMul) {
      EXPECT_EQ(n.inputs.size(), 2u) << n.name;
    }
}

// nn.LayerNorm(C) as PyTorch 1.13 exports it at opset 13.
void add_layernorm_chain(GraphMaker& m, int32_t x, int64_t c, int32_t* out) {
  Shape s{1, 4, c};
  Shape r{1, 4, 1};
  int32_t mean = m.node(OpType::kReduceMean, "ln.mean", {x}, r);
  m.last().set_attr_ints("axes", {-1});
  int32_t d = m.node(OpType::kSub, "ln.sub", {x, mean}, s);
  int32_t p = m.node(OpType::kPow, "ln.pow", {d, m.scalar("two", 2.f)}, s);
  int32_t v = m.node(OpType::kReduceMean, "ln.var", {p}, r);
  m.last().set_attr_ints("axes", {-1});
  int32_t ve = m.node(OpType::kAdd, "ln.addeps", {v, m.scalar("eps", 1e-5f)}, r);
  int32_t sd = m.node(OpType::kSqrt, "ln.sqrt", {ve}, r);
  int32_t n = m.node(OpType::kDiv, "ln.div", {d, sd}, s);
  std::vector<float> gv(static_cast<size_t>(c), 2.f), bv(static_cast<size_t>(c), 0.5f);
  int32_t gm = m.node(OpType::kMul, "ln.mul", {n, m.cst("gamma", Shape{c}, gv)}, s);
  *out = m.node(OpType::kAdd, "ln.add", {gm, m.cst("beta", Shape{c}, bv)}, s);
}

TEST(FuseLayerNorm, RecognisesPyTorchDecomposition) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 4, 8});
  int32_t y = -1;
  add_layernorm_chain(m, x, 8, &y);
  m.output(y);
  ASSERT_TRUE(fuse_layernorm(m.g).ok());
  ASSERT_EQ(m.ops(), std::vector<OpType>{OpType::kLayerNormalization});
  const Node& ln = m.g.nodes[0];
  EXPECT_EQ(ln.inputs[0], x);
  EXPECT_EQ(T(m.g, ln.inputs[1]).name, "gamma");
  EXPECT_EQ(T(m.g, ln.inputs[2]).name, "beta");
  EXPECT_EQ(ln.outputs[0], y);
  EXPECT_EQ(ln.attr_int("axis", 0), -1);
  EXPECT_FLOAT_EQ(ln.attr_float("epsilon", 0), 1e-5f);
}

TEST(FuseLayerNorm, LeavesChainWithExtraConsumerAlone) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 4, 8});
  int32_t y = -1;
  add_layernorm_chain(m, x, 8, &y);
  m.output(y);
  m.output(m.g.nodes[0].outputs[0]);  // the mean is needed elsewhere
  const size_t before = m.g.nodes.size();
  ASSERT_TRUE(fuse_layernorm(m.g).ok());
  EXPECT_EQ(m.g.nodes.size(), before);
}

TEST(FuseGelu, RecognisesBothMultiplicationOrders) {
  for (int variant = 0; variant < 2; ++variant) {
    GraphMaker m;
    Shape s{2, 5};
    int32_t x = m.input("x", s);
    int32_t pre = m.node(OpType::kRelu, "pre", {x}, s);
    int32_t out = -1;
    if (variant == 0) {  // PyTorch 1.13: Div Erf Add Mul(x, .) Mul(., 0.5)
      int32_t dv = m.node(OpType::kDiv, "div", {pre, m.scalar("sqrt2", 1.4142135f)}, s);
      int32_t e = m.node(OpType::kErf, "erf", {dv}, s);
      int32_t a = m.node(OpType::kAdd, "add", {e, m.scalar("one", 1.f)}, s);
      int32_t m1 = m.node(OpType::kMul, "mul", {pre, a}, s);
      out = m.node(OpType::kMul, "half", {m1, m.scalar("h", 0.5f)}, s);
    } else {  // 0.5 * x first, 1/sqrt(2) as a Mul
      int32_t h = m.node(OpType::kMul, "half", {m.scalar("h", 0.5f), pre}, s);
      int32_t dv = m.node(OpType::kMul, "scale", {pre, m.scalar("rsqrt2", 0.70710678f)}, s);
      int32_t e = m.node(OpType::kErf, "erf", {dv}, s);
      int32_t a = m.node(OpType::kAdd, "add", {m.scalar("one", 1.f), e}, s);
      out = m.node(OpType::kMul, "mul", {a, h}, s);
    }
    m.output(out);
    ASSERT_TRUE(fuse_gelu(m.g).ok());
    ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kRelu, OpType::kGelu})) << variant;
    EXPECT_EQ(m.g.nodes[1].inputs, std::vector<int32_t>{pre});
    EXPECT_EQ(m.g.nodes[1].outputs[0], out);
    EXPECT_TRUE(m.ordered());
  }
}

TEST(FuseGelu, WrongConstantIsNotGelu) {
  GraphMaker m;
  Shape s{4};
  int32_t x = m.input("x", s);
  int32_t dv = m.node(OpType::kDiv, "div", {x, m.scalar("c", 2.f)}, s);
  int32_t e = m.node(OpType::kErf, "erf", {dv}, s);
  int32_t a = m.node(OpType::kAdd, "add", {e, m.scalar("one", 1.f)}, s);
  int32_t m1 = m.node(OpType::kMul, "mul", {x, a}, s);
  m.output(m.node(OpType::kMul, "half", {m1, m.scalar("h", 0.5f)}, s));
  ASSERT_TRUE(fuse_gelu(m.g).ok());
  EXPECT_EQ(m.g.nodes.size(), 5u);
}

TEST(FuseHardSwish, HardSigmoidTimesInputThenConvAbsorbsIt) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{1, 1, 2, 2});
  int32_t w = m.cst("w", Shape{1, 1, 1, 1}, {1});
  int32_t c = m.node(OpType::kConv, "conv", {x, w}, Shape{1, 1, 2, 2});
  int32_t h = m.node(OpType::kHardSigmoid, "hsig", {c}, Shape{1, 1, 2, 2});
  m.last().set_attr_float("alpha", 1.f / 6.f);
  int32_t y = m.node(OpType::kMul, "mul", {c, h}, Shape{1, 1, 2, 2});
  // Default alpha (0.2) is plain HardSigmoid: left alone.
  int32_t h2 = m.node(OpType::kHardSigmoid, "hsig2", {y}, Shape{1, 1, 2, 2});
  int32_t y2 = m.node(OpType::kMul, "mul2", {y, h2}, Shape{1, 1, 2, 2});
  m.output(y2);
  ASSERT_TRUE(fuse_hardswish(m.g).ok());
  ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kConv, OpType::kHardSwish, OpType::kHardSigmoid, OpType::kMul}));
  ASSERT_TRUE(fuse_conv_activation(m.g).ok());
  ASSERT_EQ(m.ops(), (std::vector<OpType>{OpType::kConv, OpType::kHardSigmoid, OpType::kMul}));
  EXPECT_EQ(m.g.nodes[0].attr_string("activation", ""), "hardswish");
  EXPECT_EQ(m.g.nodes[0].outputs[0], y);
}

TEST(DeadCode, DropsUnreachableNodesAndRenumbers) {
  GraphMaker m;
  int32_t x = m.input("x", Shape{3});
  int32_t unused_in = m.input("unused", Shape{3});
  (void)unused_in;
  m.cst("orphan", Shape{3}, {1, 2, 3});
  int32_t dead = m.node(OpType::kSigmoid, "dead", {x}, Shape{3});
  m.node(OpType::kRelu, "dead2", {dead}, Shape{3});
  int32_t y = m.node(OpType::kRelu, "live", {x}, Shape{3});
  m.output(y);
  const size_t storage_before = m.g.storage.size();
  ASSERT_TRUE(eliminate_dead_code(m.g).ok());
  ASSERT_EQ(m.ops(), std::vector<OpType>{OpType::kRelu});
  EXPECT_EQ(m.g.tensors.size(), 3u);  // x, unused (interface), y
  EXPECT_EQ(m.g.inputs.size(), 2u);
  EXPECT_EQ(m.g.tensors[static_cast<size_t>(m.g.outputs[0])].name, "live.out");
  EXPECT_LT(m.g.storage.size(), storage_before);
  if (ops_available({OpType::kRelu})) {
    EXPECT_TRUE(check_graph(m.g).ok());
  }
}

TEST(CheckGraph, CatchesUseBeforeDefinitionAndShapeDrift) {
  if (!ops_available({OpType::kRelu})) GTEST_SKIP() << "Relu op not registered yet";
  GraphMaker m;
  int32_t x = m.input("x", Shape{3});
  int32_t a = m.node(OpType::kRelu, "a", {x}, Shape{3});
  m.output(m.node(OpType::kRelu, "b", {a}, Shape{3}));
  ASSERT_TRUE(check_graph(m.g).ok());
  std::swap(m.g.nodes[0], m.g.nodes[1]);
  EXPECT_NE(check_graph(m.g).message().find("used before it is produced"), std::string::npos);
  std::swap(m.g.nodes[0], m.g.nodes[1]);
  m.g.tensors[static_cast<size_t>(a)].shape = Shape{4};
  EXPECT_NE(check_graph(m.g).message().find("infers as"), std::string::npos);
}

}  // namespace
}  // namespace synet
