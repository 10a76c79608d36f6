// graph_quantizer on a split PSP head (pass_fuse_resize_conv's form):
//   P = Conv+relu(X_small)  -> ResizeConv(P, Wb) -> r
//   Y = Conv+relu(X, Wx, residual = r)
// The ResizeConv gets the INT8 form: uint8 P straight from the branch QConv
// (no Quantize / Dequantize between them), int8 weights per output channel,
// scale = w_scale · x_scale, float output (quantized once, as the trunk
// QConv's residual). Its output needs no range of its own beyond that
// residual's, and the INT8 graph tracks the FP32 one.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "calib_test_util.h"
#include "graph_quantizer.h"

namespace synet::calib {
namespace {

using test::make_node;
using test::random_vec;

struct PspNet {
  Graph g;
  int32_t xs = -1, x = -1, p = -1, r = -1, y = -1;
};

PspNet psp_net() {
  std::mt19937 rng(5);
  PspNet n;
  Graph& g = n.g;
  n.xs = g.add_tensor("xs", DType::kFloat32, Shape{1, 6, 2, 2}, TensorKind::kInput);
  n.x = g.add_tensor("x", DType::kFloat32, Shape{1, 5, 8, 10}, TensorKind::kInput);
  const std::vector<float> wp = random_vec(4 * 6, rng, -0.5f, 0.5f);
  const std::vector<float> wb = random_vec(7 * 4 * 9, rng, -0.3f, 0.3f);
  const std::vector<float> wx = random_vec(7 * 5 * 9, rng, -0.3f, 0.3f);
  const std::vector<float> bx = random_vec(7, rng, -0.1f, 0.1f);
  const int32_t wpt = g.add_constant("wp", DType::kFloat32, Shape{4, 6, 1, 1}, wp.data());
  const int32_t wbt = g.add_constant("wb", DType::kFloat32, Shape{7, 4, 3, 3}, wb.data());
  const int32_t wxt = g.add_constant("wx", DType::kFloat32, Shape{7, 5, 3, 3}, wx.data());
  const int32_t bxt = g.add_constant("bx", DType::kFloat32, Shape{7}, bx.data());
  n.p = g.add_tensor("p", DType::kFloat32, Shape{1, 4, 2, 2}, TensorKind::kIntermediate);
  n.r = g.add_tensor("r", DType::kFloat32, Shape{1, 7, 8, 10}, TensorKind::kIntermediate);
  n.y = g.add_tensor("y", DType::kFloat32, Shape{1, 7, 8, 10}, TensorKind::kIntermediate);
  Node branch = make_node("branch", OpType::kConv, {n.xs, wpt}, {n.p});
  branch.set_attr_string("activation", "relu");
  Node rc = make_node("rc", OpType::kResizeConv, {n.p, wbt}, {n.r});
  rc.set_attr_string("mode", "linear");
  rc.set_attr_string("coordinate_transformation_mode", "align_corners");
  rc.set_attr_ints("resize_shape", {8, 10});
  rc.set_attr_floats("resize_scales", {4.f, 5.f});
  rc.set_attr_ints("pads", {1, 1, 1, 1});
  Node trunk = make_node("trunk", OpType::kConv, {n.x, wxt, bxt, n.r}, {n.y});
  trunk.set_attr_string("activation", "relu");
  trunk.set_attr_ints("pads", {1, 1, 1, 1});
  g.nodes = {branch, rc, trunk};
  g.inputs = {n.xs, n.x};
  g.outputs = {n.y};
  return n;
}

TEST(GraphQuantizerResizeConv, BranchGemmGoesInt8OnTheBranchesUint8Output) {
  PspNet n = psp_net();
  const std::vector<int32_t> need = tensors_needing_ranges(n.g);
  for (int32_t t : {n.xs, n.p, n.x, n.r, n.y})
    EXPECT_NE(std::find(need.begin(), need.end(), t), need.end()) << n.g.tensors[static_cast<size_t>(t)].name;
  EXPECT_EQ(quantizable_nodes(n.g), (std::vector<std::string>{"branch", "rc", "trunk"}));

  // Ranges from the FP32 graph itself, min / max over one random input.
  std::mt19937 rng(9);
  const std::vector<float> xs = random_vec(24, rng, -1.f, 1.f), x = random_vec(400, rng, -1.f, 1.f);
  Graph probe = n.g;
  probe.outputs = {n.p, n.r, n.y};
  const auto fp = test::run_graph(probe, {{"xs", xs}, {"x", x}}, {"p", "r", "y"});
  ASSERT_EQ(fp.size(), 3u);
  auto minmax = [](const std::vector<float>& v) {
    return uint8_params(Range{std::min(0.f, *std::min_element(v.begin(), v.end())),
                              std::max(0.f, *std::max_element(v.begin(), v.end()))});
  };
  std::map<int32_t, QuantParams> ranges;
  ranges[n.xs] = minmax(xs);
  ranges[n.x] = minmax(x);
  ranges[n.p] = minmax(fp[0]);
  ranges[n.r] = minmax(fp[1]);
  ranges[n.y] = minmax(fp[2]);
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, {}, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(sum.quantized, 2);
  EXPECT_EQ(sum.quantized_resize_conv, 1);

  const Node* rc = nullptr;
  const Node* branch = nullptr;
  for (const Node& nd : q->nodes) {
    if (nd.name == "rc") rc = &nd;
    if (nd.name == "branch") branch = &nd;
  }
  ASSERT_NE(rc, nullptr);
  ASSERT_NE(branch, nullptr);
  ASSERT_EQ(rc->inputs.size(), 4u);
  EXPECT_EQ(rc->inputs[0], branch->outputs[0]);  // the QConv's uint8 output, no Dequantize / Quantize between
  EXPECT_EQ(q->tensors[static_cast<size_t>(rc->inputs[0])].dtype, DType::kUint8);
  EXPECT_EQ(q->tensors[static_cast<size_t>(rc->inputs[1])].dtype, DType::kInt8);
  EXPECT_EQ(rc->inputs[2], -1);
  EXPECT_EQ(rc->attr_int("x_zero_point", -1), ranges[n.p].zero_point);
  const TensorInfo& out = q->tensors[static_cast<size_t>(rc->outputs[0])];  // float, as before
  EXPECT_EQ(out.name, "r");
  EXPECT_EQ(out.dtype, DType::kFloat32);
  // scale[o] = (max|w[o]| / 127) · x_scale.
  const TensorInfo& st = q->tensors[static_cast<size_t>(rc->inputs[3])];
  const TensorInfo& wb = n.g.tensors[static_cast<size_t>(n.g.nodes[1].inputs[1])];
  for (int64_t o = 0; o < 7; ++o) {
    float m = 0.f;
    for (int64_t k = 0; k < 36; ++k) m = std::max(m, std::fabs(wb.as<float>()[o * 36 + k]));
    EXPECT_FLOAT_EQ(st.as<float>()[o], m / 127.f * ranges[n.p].scale) << o;
  }

  // The INT8 graph tracks the FP32 one to within a few output levels.
  q->outputs = {q->outputs[0]};
  const auto iq = test::run_graph(*q, {{"xs", xs}, {"x", x}}, {q->tensors[static_cast<size_t>(q->outputs[0])].name});
  ASSERT_EQ(iq.size(), 1u);
  ASSERT_EQ(iq[0].size(), fp[2].size());
  float worst = 0.f;
  for (size_t i = 0; i < fp[2].size(); ++i) worst = std::max(worst, std::fabs(iq[0][i] - fp[2][i]));
  EXPECT_LE(worst, 4.f * ranges[n.y].scale);
}

TEST(GraphQuantizerResizeConv, KeptInFp32ByName) {
  PspNet n = psp_net();
  EXPECT_EQ(quantizable_nodes(n.g, {"rc"}), (std::vector<std::string>{"branch", "trunk"}));
  std::map<int32_t, QuantParams> ranges;
  for (int32_t t : tensors_needing_ranges(n.g, {"rc"})) ranges[t] = uint8_params(Range{-1.f, 1.f});
  QuantizeOptions opt;
  opt.keep_fp32 = {"rc"};
  QuantizeSummary sum;
  auto q = quantize_graph(n.g, ranges, opt, &sum);
  ASSERT_TRUE(q.ok()) << q.status().to_string();
  EXPECT_EQ(sum.quantized_resize_conv, 0);
  for (const Node& nd : q->nodes)
    if (nd.name == "rc") {
      EXPECT_EQ(nd.inputs.size(), 2u);
      EXPECT_EQ(q->tensors[static_cast<size_t>(nd.inputs[0])].dtype, DType::kFloat32);
    }
}

}  // namespace
}  // namespace synet::calib
