// pass_fuse_resize_conv: Conv(Concat(X, Resize(P_1), ..., Resize(P_n))) is
// rewritten into a Conv over the kept Concat inputs whose residual is fed by a
// chain of ResizeConv nodes, one per upsampled small map (a PSP head). Checks
// the rewritten graph's structure, that its output equals the unfused
// (fuse=false) import's, and that the patterns the pass must leave alone
// (a large map, a Concat read elsewhere or a graph output, nothing kept, kept
// channels not one run, ...) stay a Concat + Resize. Outputs are computed by
// the importer's constant folder with every graph input bound as a constant
// (the reference kernels); one test also runs the fused graph in a Session on
// the scalar and the best kernel set (the factorised ResizeConv kernel).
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
using testing::randf;

using Inputs = std::map<std::string, std::vector<float>>;

constexpr int64_t kC = 8, kH = 12, kW = 16;  // the trunk features X

size_t numel(const std::vector<int64_t>& dims) {
  size_t n = 1;
  for (int64_t d : dims) n *= static_cast<size_t>(d);
  return n;
}

void attr_s(onnx::NodeProto* n, const std::string& name, const std::string& v) {
  auto* a = n->add_attribute();
  a->set_name(name);
  a->set_type(onnx::AttributeProto::STRING);
  a->set_s(v);
}

ImportOptions unfused() {
  ImportOptions o;
  o.fuse = false;
  return o;
}

// |got - want| <= rel * max|want| over the whole tensor (the fused graph sums
// the same products in another order).
void expect_close(const std::vector<float>& got, const std::vector<float>& want, float rel = 1e-5f) {
  ASSERT_EQ(got.size(), want.size());
  ASSERT_FALSE(want.empty());
  float scale = 0.f;
  for (float v : want) scale = std::max(scale, std::fabs(v));
  const float tol = rel * std::max(scale, 1.f);
  for (size_t i = 0; i < got.size(); ++i) ASSERT_NEAR(got[i], want[i], tol) << "at " << i;
}

size_t count(const Graph& g, OpType op) {
  return static_cast<size_t>(std::count_if(g.nodes.begin(), g.nodes.end(), [op](const Node& n) { return n.op == op; }));
}

const Node* find_node(const Graph& g, const std::string& name) {
  for (const Node& n : g.nodes)
    if (n.name == name) return &n;
  return nullptr;
}

const Node* producer_of(const Graph& g, int32_t t) {
  for (const Node& n : g.nodes)
    for (int32_t o : n.outputs)
      if (o == t) return &n;
  return nullptr;
}

const TensorInfo& tensor_of(const Graph& g, int32_t t) { return g.tensors.at(static_cast<size_t>(t)); }

// Random inputs for every graph input of `b`.
Inputs random_inputs(OnnxBuilder& b, uint32_t seed) {
  Inputs in;
  const onnx::GraphProto& g = b.model().graph();
  for (const auto& vi : g.input()) {
    std::vector<int64_t> dims;
    for (const auto& d : vi.type().tensor_type().shape().dim()) dims.push_back(d.dim_value());
    in[vi.name()] = randf(numel(dims), seed++);
  }
  return in;
}

// The fused and the unfused import agree on every graph output.
void expect_same_outputs(const OnnxBuilder& b, const Inputs& in) {
  auto fused = b.import();
  auto plain = b.import(unfused());
  ASSERT_TRUE(fused.ok()) << fused.status().to_string();
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  const auto got = testing::fold_with_inputs(std::move(*fused), in);
  const auto want = testing::fold_with_inputs(std::move(*plain), in);
  ASSERT_EQ(got.size(), want.size());
  ASSERT_FALSE(want.empty());
  for (size_t i = 0; i < want.size(); ++i) {
    SCOPED_TRACE("output " + std::to_string(i));
    expect_close(got[i], want[i]);
  }
}

// How a branch is resized to the trunk's size.
struct ResizeSpec {
  std::string mode = "linear";
  std::string coord = "half_pixel";
  std::string nearest_mode;   // empty: the default
  std::vector<float> scales;  // empty: resized by `sizes`
  bool empty_scales = false;  // with sizes: an empty `scales` initializer (PyTorch export) instead of ""
};

ResizeSpec linear(const std::string& coord = "half_pixel", std::vector<float> scales = {}) {
  ResizeSpec r;
  r.coord = coord;
  r.scales = std::move(scales);
  return r;
}
ResizeSpec nearest(const std::string& coord, const std::string& nearest_mode, std::vector<float> scales = {}) {
  ResizeSpec r = linear(coord, std::move(scales));
  r.mode = "nearest";
  r.nearest_mode = nearest_mode;
  return r;
}

// Resize(in [n, c, ., .]) to [n, c, h, w]; returns the output's name.
std::string add_resize(OnnxBuilder& b, const std::string& in, int64_t n, int64_t c, int64_t h, int64_t w,
                       const ResizeSpec& r) {
  const std::string out = in + "_up";
  onnx::NodeProto* node = nullptr;
  if (!r.scales.empty()) {
    b.init_f32(in + "_scales", {4}, r.scales);
    node = b.node("Resize", {in, "", in + "_scales"}, {out}, in + "_resize");
  } else {
    b.init_i64(in + "_sizes", {4}, {n, c, h, w});
    std::string scales;
    if (r.empty_scales) {
      scales = in + "_noscales";
      b.init_f32(scales, {0}, {});
    }
    node = b.node("Resize", {in, "", scales, in + "_sizes"}, {out}, in + "_resize");
  }
  attr_s(node, "mode", r.mode);
  attr_s(node, "coordinate_transformation_mode", r.coord);
  if (!r.nearest_mode.empty()) attr_s(node, "nearest_mode", r.nearest_mode);
  return out;
}

// A PSP pooled branch: AveragePool(x) to h x w, a 1x1 Conv to c channels and
// a Relu; returns the pooled map's name (before any Resize).
std::string add_pooled_branch(OnnxBuilder& b, const std::string& x, const std::string& name, int64_t h, int64_t w,
                              int64_t c, uint32_t seed) {
  const int64_t sh = kH / h, sw = kW / w;
  auto* pool = b.node("AveragePool", {x}, {name + "_pool"}, name + "_pool");
  OnnxBuilder::attr_ints(pool, "kernel_shape", {kH - (h - 1) * sh, kW - (w - 1) * sw});
  OnnxBuilder::attr_ints(pool, "strides", {sh, sw});
  b.init_f32(name + "_w", {c, kC, 1, 1}, randf(static_cast<size_t>(c * kC), seed));
  b.init_f32(name + "_b", {c}, randf(static_cast<size_t>(c), seed + 1));
  b.node("Conv", {name + "_pool", name + "_w", name + "_b"}, {name + "_proj"}, name + "_proj");
  b.node("Relu", {name + "_proj"}, {name}, name + "_relu");
  return name;
}

struct ConvSpec {
  int64_t out_c = 6, k = 3, stride = 1, dilation = 1, pad = 1;
  int64_t axis = 1;  // the Concat's
};

ConvSpec strided_dilated() {
  ConvSpec s;
  s.stride = 2;
  s.dilation = 2;
  s.pad = 2;
  return s;
}
ConvSpec concat_axis(int64_t axis) {
  ConvSpec s;
  s.axis = axis;
  return s;
}

// Conv(Concat(inputs), W, B) named "head", then a Relu to graph output "y".
void add_head(OnnxBuilder& b, const std::vector<std::string>& inputs, int64_t in_c, const ConvSpec& s, uint32_t seed) {
  OnnxBuilder::attr_i(b.node("Concat", inputs, {"cat"}, "cat"), "axis", s.axis);
  b.init_f32("head_w", {s.out_c, in_c, s.k, s.k}, randf(static_cast<size_t>(s.out_c * in_c * s.k * s.k), seed));
  b.init_f32("head_b", {s.out_c}, randf(static_cast<size_t>(s.out_c), seed + 1));
  auto* conv = b.node("Conv", {"cat", "head_w", "head_b"}, {"conv"}, "head");
  OnnxBuilder::attr_ints(conv, "kernel_shape", {s.k, s.k});
  OnnxBuilder::attr_ints(conv, "pads", {s.pad, s.pad, s.pad, s.pad});
  OnnxBuilder::attr_ints(conv, "strides", {s.stride, s.stride});
  OnnxBuilder::attr_ints(conv, "dilations", {s.dilation, s.dilation});
  b.node("Relu", {"conv"}, {"y"}, "head_relu");
  b.output("y");
}

// Checks the rewritten head: `branches` ResizeConv nodes chained through
// their residual into the Conv "head", whose input 0 is `conv_input` and whose
// W has `kept_c` input channels; no Resize / Concat left beyond `concats`.
void expect_rewritten(const Graph& g, size_t branches, const std::string& conv_input, int64_t kept_c,
                      size_t concats = 0, size_t resizes = 0) {
  EXPECT_EQ(count(g, OpType::kResizeConv), branches);
  EXPECT_EQ(count(g, OpType::kConcat), concats);
  EXPECT_EQ(count(g, OpType::kResize), resizes);
  const Node* conv = find_node(g, "head");
  ASSERT_NE(conv, nullptr);
  ASSERT_EQ(conv->op, OpType::kConv);
  EXPECT_EQ(conv->attr_string("activation", ""), "relu");
  ASSERT_GE(conv->inputs.size(), 4u);
  EXPECT_EQ(tensor_of(g, conv->inputs[0]).name, conv_input);
  const TensorInfo& w = tensor_of(g, conv->inputs[1]);
  EXPECT_TRUE(w.is_constant());
  EXPECT_EQ(w.shape[1], kept_c);
  // Walk the residual chain back from the Conv.
  int32_t t = conv->inputs[3];
  size_t chain = 0;
  while (t >= 0) {
    const Node* rc = producer_of(g, t);
    if (rc == nullptr) break;  // a graph input or constant residual
    ASSERT_EQ(rc->op, OpType::kResizeConv) << rc->name;
    ASSERT_EQ(rc->outputs.size(), 1u);
    EXPECT_EQ(tensor_of(g, rc->outputs[0]).shape, tensor_of(g, conv->outputs[0]).shape);
    EXPECT_TRUE(tensor_of(g, rc->inputs[1]).is_constant());
    ++chain;
    t = rc->inputs.size() > 2 ? rc->inputs[2] : -1;
  }
  EXPECT_EQ(chain, branches);
}

void expect_not_rewritten(const OnnxBuilder& b) {
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(count(*g, OpType::kResizeConv), 0u);
  EXPECT_GE(count(*g, OpType::kConcat), 1u);
  EXPECT_GE(count(*g, OpType::kResize), 1u);
}

// The PSP head of case 1: X, then 1x1, 2x2 and 3x3 pooled maps resized
// (bilinear; align_corners by scales, half_pixel by scales, pytorch_half_pixel
// by sizes) back to 12x16.
OnnxBuilder psp_model() {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  const std::string p1 = add_pooled_branch(b, "x", "p1", 1, 1, 4, 10);
  const std::string p2 = add_pooled_branch(b, "x", "p2", 2, 2, 4, 20);
  const std::string p3 = add_pooled_branch(b, "x", "p3", 3, 3, 4, 30);
  const ResizeSpec r1 = linear("align_corners", {1.f, 1.f, 12.f, 16.f});
  const ResizeSpec r2 = linear("half_pixel", {1.f, 1.f, 6.f, 8.f});
  const ResizeSpec r3 = linear("pytorch_half_pixel");
  add_head(b,
           {"x", add_resize(b, p1, 1, 4, kH, kW, r1), add_resize(b, p2, 1, 4, kH, kW, r2),
            add_resize(b, p3, 1, 4, kH, kW, r3)},
           kC + 12, ConvSpec{}, 40);
  return b;
}

TEST(FuseResizeConv, PspHeadIsRewrittenAndMatches) {
  OnnxBuilder b = psp_model();
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  expect_rewritten(*g, 3, "x", kC);
  for (const Node& n : g->nodes) {
    if (n.op != OpType::kResizeConv) continue;
    EXPECT_EQ(tensor_of(*g, n.inputs[1]).shape, (Shape{6, 4, 3, 3})) << n.name;
  }
  auto plain = b.import(unfused());
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  EXPECT_EQ(count(*plain, OpType::kResize), 3u);
  EXPECT_EQ(count(*plain, OpType::kConcat), 1u);
  expect_same_outputs(b, random_inputs(b, 1));
}

// Stride 2, dilation 2 (pads 2); nearest upsampling (default and PyTorch's
// asymmetric + floor), linear by sizes with an empty `scales` initializer,
// and a scale whose product is truncated (3 * 5.5 = 16.5 -> 16).
TEST(FuseResizeConv, StridedDilatedNearestMatches) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  const std::string p1 = add_pooled_branch(b, "x", "p1", 2, 2, 4, 10);
  const std::string p2 = add_pooled_branch(b, "x", "p2", 3, 3, 4, 20);
  const std::string p3 = add_pooled_branch(b, "x", "p3", 1, 2, 3, 30);
  const std::string p4 = add_pooled_branch(b, "x", "p4", 3, 4, 2, 40);
  const ResizeSpec r1 = nearest("half_pixel", "", {1.f, 1.f, 6.f, 8.f});
  const ResizeSpec r2 = nearest("asymmetric", "floor", {1.f, 1.f, 4.f, 5.5f});
  ResizeSpec r3 = linear("align_corners");
  r3.empty_scales = true;
  const ResizeSpec r4 = nearest("half_pixel", "round_prefer_ceil");
  add_head(b,
           {"x", add_resize(b, p1, 1, 4, kH, kW, r1), add_resize(b, p2, 1, 4, kH, kW, r2),
            add_resize(b, p3, 1, 3, kH, kW, r3), add_resize(b, p4, 1, 2, kH, kW, r4)},
           kC + 13, strided_dilated(), 50);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  expect_rewritten(*g, 4, "x", kC);
  EXPECT_EQ(tensor_of(*g, g->outputs[0]).shape, (Shape{1, 6, 6, 8}));
  expect_same_outputs(b, random_inputs(b, 2));
}

// Two kept inputs, one run of channels, then a Resize branch: the Conv reads a
// new Concat of the two.
TEST(FuseResizeConv, TwoKeptInputsGetTheirOwnConcat) {
  OnnxBuilder b;
  b.input("x1", {1, 5, kH, kW});
  b.input("x2", {1, 3, kH, kW});
  b.input("p", {1, 4, 3, 4});
  add_head(b, {"x1", "x2", add_resize(b, "p", 1, 4, kH, kW, linear())}, 12, ConvSpec{}, 60);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  const Node* conv = find_node(*g, "head");
  ASSERT_NE(conv, nullptr);
  const Node* cat = producer_of(*g, conv->inputs[0]);
  ASSERT_NE(cat, nullptr);
  ASSERT_EQ(cat->op, OpType::kConcat);
  ASSERT_EQ(cat->inputs.size(), 2u);
  EXPECT_EQ(tensor_of(*g, cat->inputs[0]).name, "x1");
  EXPECT_EQ(tensor_of(*g, cat->inputs[1]).name, "x2");
  EXPECT_EQ(tensor_of(*g, conv->inputs[0]).shape, (Shape{1, 8, kH, kW}));
  expect_rewritten(*g, 1, tensor_of(*g, conv->inputs[0]).name, 8, /*concats=*/1);
  expect_same_outputs(b, random_inputs(b, 3));
}

// A Conv that already fused a residual Add: the first ResizeConv takes it.
// Negative concat axis (-3), batch 2.
TEST(FuseResizeConv, ConvResidualStartsTheChain) {
  OnnxBuilder b;
  b.input("x", {2, kC, kH, kW});
  b.input("p1", {2, 4, 1, 1});
  b.input("p2", {2, 4, 2, 2});
  b.input("r", {2, 6, kH, kW});
  OnnxBuilder::attr_i(b.node("Concat",
                             {"x", add_resize(b, "p1", 2, 4, kH, kW, linear("half_pixel", {1.f, 1.f, 12.f, 16.f})),
                              add_resize(b, "p2", 2, 4, kH, kW, linear("align_corners"))},
                             {"cat"}, "cat"),
                      "axis", -3);
  b.init_f32("head_w", {6, 16, 3, 3}, randf(6 * 16 * 9, 70));
  b.init_f32("head_b", {6}, randf(6, 71));
  auto* conv = b.node("Conv", {"cat", "head_w", "head_b"}, {"conv"}, "head");
  OnnxBuilder::attr_ints(conv, "pads", {1, 1, 1, 1});
  b.node("Add", {"conv", "r"}, {"sum"});
  b.node("Relu", {"sum"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  expect_rewritten(*g, 2, "x", kC);
  // The chain's first node reads the Add's other operand.
  bool found = false;
  for (const Node& n : g->nodes)
    if (n.op == OpType::kResizeConv && n.inputs.size() > 2 && n.inputs[2] >= 0 &&
        tensor_of(*g, n.inputs[2]).name == "r")
      found = true;
  EXPECT_TRUE(found);
  expect_same_outputs(b, random_inputs(b, 4));
}

// A large map (8x8 -> 12x16: more than a quarter of the resized area) stays
// with the Conv; on its own it leaves nothing to rewrite.
TEST(FuseResizeConv, LargeMapIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("p", {1, 4, 8, 8});
  add_head(b, {"x", add_resize(b, "p", 1, 4, kH, kW, linear())}, kC + 4, ConvSpec{}, 80);
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 5));
}

// ... and next to a small map, only the small one becomes a ResizeConv: the
// Conv keeps X and the large map's Resize (contiguous channels).
TEST(FuseResizeConv, LargeMapIsKeptBesideASmallOne) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("big", {1, 4, 8, 8});
  b.input("small", {1, 4, 2, 2});
  add_head(b,
           {"x", add_resize(b, "big", 1, 4, kH, kW, linear()),
            add_resize(b, "small", 1, 4, kH, kW, linear("half_pixel", {1.f, 1.f, 6.f, 8.f}))},
           kC + 8, ConvSpec{}, 90);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  const Node* conv = find_node(*g, "head");
  ASSERT_NE(conv, nullptr);
  expect_rewritten(*g, 1, tensor_of(*g, conv->inputs[0]).name, kC + 4, /*concats=*/1, /*resizes=*/1);
  expect_same_outputs(b, random_inputs(b, 6));
}

// The Concat's output is also read by another node.
TEST(FuseResizeConv, ConcatWithAnotherReaderIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("p", {1, 4, 2, 2});
  add_head(b, {"x", add_resize(b, "p", 1, 4, kH, kW, linear())}, kC + 4, ConvSpec{}, 100);
  b.node("Sigmoid", {"cat"}, {"cat_sig"});
  b.output("cat_sig");
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 7));
}

// The Concat's output is a graph output.
TEST(FuseResizeConv, ConcatThatIsAGraphOutputIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("p", {1, 4, 2, 2});
  add_head(b, {"x", add_resize(b, "p", 1, 4, kH, kW, linear())}, kC + 4, ConvSpec{}, 110);
  b.output("cat");
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 8));
}

// The Resize's output is also read by another node (only the Concat may read it).
TEST(FuseResizeConv, ResizeWithAnotherReaderIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("p", {1, 4, 2, 2});
  const std::string up = add_resize(b, "p", 1, 4, kH, kW, linear());
  add_head(b, {"x", up}, kC + 4, ConvSpec{}, 120);
  b.node("Sigmoid", {up}, {"up_sig"});
  b.output("up_sig");
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 9));
}

// Every Concat input is a Resize: nothing would be left for the Conv.
TEST(FuseResizeConv, AllInputsResizedIsNotRewritten) {
  OnnxBuilder b;
  b.input("p1", {1, 4, 2, 2});
  b.input("p2", {1, 4, 3, 3});
  add_head(b, {add_resize(b, "p1", 1, 4, kH, kW, linear()), add_resize(b, "p2", 1, 4, kH, kW, linear())}, 8, ConvSpec{},
           130);
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 10));
}

// Resize, X, Resize, Y: the kept channels (X's and Y's) are not one run of W.
TEST(FuseResizeConv, KeptInputsNotContiguousIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, kC, kH, kW});
  b.input("x2", {1, 3, kH, kW});
  b.input("p1", {1, 4, 2, 2});
  b.input("p2", {1, 4, 3, 3});
  add_head(b, {add_resize(b, "p1", 1, 4, kH, kW, linear()), "x", add_resize(b, "p2", 1, 4, kH, kW, linear()), "x2"},
           kC + 11, ConvSpec{}, 140);
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 11));
}

// A Concat over H (axis 2) is not a split of the Conv's input channels.
TEST(FuseResizeConv, ConcatOverHeightIsNotRewritten) {
  OnnxBuilder b;
  b.input("x", {1, 4, kH, kW});
  b.input("p", {1, 4, 2, 2});
  add_head(b, {"x", add_resize(b, "p", 1, 4, kH, kW, linear())}, 4, concat_axis(2), 150);
  expect_not_rewritten(b);
  expect_same_outputs(b, random_inputs(b, 12));
}

// The fused PSP head through a deploy file and a Session (the factorised
// kernel on the best kernel set, the reference on scalar), 2 threads, against
// the unfused graph.
TEST(FuseResizeConv, DeployFileRunsInSessionOnEveryKernelSet) {
  OnnxBuilder b = psp_model();
  const Inputs in = random_inputs(b, 13);
  auto plain = b.import(unfused());
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  const auto want = testing::fold_with_inputs(std::move(*plain), in);
  ASSERT_EQ(want.size(), 1u);

  auto fused = b.import();
  ASSERT_TRUE(fused.ok()) << fused.status().to_string();
  ASSERT_EQ(count(*fused, OpType::kResizeConv), 3u);
  for (const char* isa : {"scalar", ""}) {
    SCOPED_TRACE(*isa ? isa : "best");
    const std::vector<float> out = testing::run_deployed(*fused, in, isa, "y");
    ASSERT_EQ(out.size(), want[0].size());
    expect_close(out, want[0]);
  }
}

}  // namespace
}  // namespace synet
