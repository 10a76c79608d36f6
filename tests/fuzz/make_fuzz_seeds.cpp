// Writes a few valid .synet files into a directory, the fuzzer's seed corpus:
// usage: make_fuzz_seeds <dir>
#include <cstdio>
#include <string>
#include <vector>

#include "deploy/deploy_writer.h"
#include "graph.h"

namespace {

using namespace synet;  // NOLINT

Graph conv_reshape_graph() {
  Graph g;
  const int32_t image = g.add_tensor("image", DType::kFloat32, Shape{1, 3, 4, 4}, TensorKind::kInput);
  std::vector<float> w(2 * 3 * 3 * 3, 0.5f);
  const int32_t weight = g.add_constant("conv.weight", DType::kFloat32, Shape{2, 3, 3, 3}, w.data());
  const float bias_v[2] = {0.5f, -1.5f};
  const int32_t bias = g.add_constant("conv.bias", DType::kFloat32, Shape{2}, bias_v);
  const int64_t shape_v[2] = {1, -1};
  const int32_t shape = g.add_constant("shape", DType::kInt64, Shape{2}, shape_v);
  const uint8_t mask_v[3] = {1, 0, 1};
  g.add_constant("mask", DType::kBool, Shape{3}, mask_v);
  g.add_constant("empty", DType::kFloat32, Shape{0, 4}, nullptr);
  const int32_t conv_out = g.add_tensor("conv_out", DType::kFloat32, Shape{1, 2, 4, 4}, TensorKind::kIntermediate);
  const int32_t flat = g.add_tensor("flat", DType::kFloat32, Shape{1, 32}, TensorKind::kIntermediate);
  Node conv;
  conv.name = "Conv_0";
  conv.op = OpType::kConv;
  conv.inputs = {image, weight, bias, -1};
  conv.outputs = {conv_out};
  conv.set_attr_ints("kernel_shape", {3, 3});
  conv.set_attr_ints("pads", {1, 1, 1, 1});
  conv.set_attr_int("group", 1);
  conv.set_attr_string("activation", "relu");
  conv.set_attr_float("alpha", 0.125f);
  conv.set_attr_floats("scales", {1.f, 2.f});
  g.nodes.push_back(conv);
  Node reshape;
  reshape.name = "Reshape_1";
  reshape.op = OpType::kReshape;
  reshape.inputs = {conv_out, shape};
  reshape.outputs = {flat};
  g.nodes.push_back(reshape);
  g.inputs = {image};
  g.outputs = {flat};
  g.metadata = {{"producer", "make_fuzz_seeds"}, {"classes", "ground,obstacle"}};
  return g;
}

Graph passthrough_graph() {
  Graph g;
  const int32_t x = g.add_tensor("x", DType::kUint8, Shape{5}, TensorKind::kInput);
  g.inputs = {x};
  g.outputs = {x};
  return g;
}

Graph chain_graph() {
  Graph g;
  int32_t prev = g.add_tensor("in", DType::kInt8, Shape{2, 2}, TensorKind::kInput);
  g.inputs = {prev};
  for (int i = 0; i < 4; ++i) {
    const int32_t next = g.add_tensor("t" + std::to_string(i), DType::kInt8, Shape{2, 2}, TensorKind::kIntermediate);
    Node n;
    n.name = "Relu_" + std::to_string(i);
    n.op = OpType::kRelu;
    n.inputs = {prev};
    n.outputs = {next};
    g.nodes.push_back(n);
    prev = next;
  }
  g.outputs = {prev};
  return g;
}

// An INT8 island: QuantizeLinear -> QConv (residual, ReLU clamp) -> DequantizeLinear.
Graph int8_island_graph() {
  Graph g;
  const int32_t x = g.add_tensor("x", DType::kFloat32, Shape{1, 2, 3, 3}, TensorKind::kInput);
  const float scale_v = 0.05f;
  const uint8_t zp_v = 128;
  const int32_t s = g.add_constant("x_scale", DType::kFloat32, Shape{}, &scale_v);
  const int32_t z = g.add_constant("x_zero_point", DType::kUint8, Shape{}, &zp_v);
  const int32_t xq = g.add_tensor("x_u8", DType::kUint8, Shape{1, 2, 3, 3}, TensorKind::kIntermediate);
  std::vector<int8_t> w(2 * 2 * 3 * 3, 3);
  const int32_t wt = g.add_constant("w", DType::kInt8, Shape{2, 2, 3, 3}, w.data());
  const float rs_v[2] = {0.01f, 0.02f}, rb_v[2] = {1.f, -2.f};
  const int32_t rs = g.add_constant("requant_scale", DType::kFloat32, Shape{2}, rs_v);
  const int32_t rb = g.add_constant("requant_bias", DType::kFloat32, Shape{2}, rb_v);
  const int32_t yq = g.add_tensor("y_u8", DType::kUint8, Shape{1, 2, 3, 3}, TensorKind::kIntermediate);
  const int32_t y = g.add_tensor("y", DType::kFloat32, Shape{1, 2, 3, 3}, TensorKind::kIntermediate);
  Node q;
  q.name = "quantize";
  q.op = OpType::kQuantizeLinear;
  q.inputs = {x, s, z};
  q.outputs = {xq};
  g.nodes.push_back(q);
  Node c;
  c.name = "qconv";
  c.op = OpType::kQConv;
  c.inputs = {xq, wt, rs, rb, xq};
  c.outputs = {yq};
  c.set_attr_ints("pads", {1, 1, 1, 1});
  c.set_attr_int("x_zero_point", 128);
  c.set_attr_int("y_zero_point", 10);
  c.set_attr_int("y_min", 10);
  c.set_attr_int("residual_zero_point", 128);
  c.set_attr_float("residual_scale", 0.5f);
  g.nodes.push_back(c);
  Node d;
  d.name = "dequantize";
  d.op = OpType::kDequantizeLinear;
  d.inputs = {yq, s, z};
  d.outputs = {y};
  g.nodes.push_back(d);
  g.inputs = {x};
  g.outputs = {y};
  return g;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output-dir>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const std::pair<const char*, Graph> seeds[] = {
      {"conv_reshape.synet", conv_reshape_graph()},
      {"passthrough.synet", passthrough_graph()},
      {"chain.synet", chain_graph()},
      {"int8_island.synet", int8_island_graph()},
  };
  for (const auto& [name, graph] : seeds) {
    const Status st = write_deploy_file(graph, dir + "/" + name);
    if (!st.ok()) {
      std::fprintf(stderr, "%s: %s\n", name, st.to_string().c_str());
      return 1;
    }
  }
  return 0;
}
