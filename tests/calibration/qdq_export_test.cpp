// The QDQ ONNX rewrite (calibration/qdq_export.h) on a hand-built residual
// block, x -> Conv -> BatchNormalization -> Add(x) -> Relu -> y, with values
// worked out by hand: BN folded, int8 weights and int32 bias, Q/DQ on each
// calibrated tensor with every reader rewired, names of the graph interface
// kept, dead initializers dropped; and the refusals.
#include <gtest/gtest.h>

#include <cstring>
#include <string>
#include <vector>

#include <onnx/onnx_pb.h>

#include "qdq_export.h"

namespace synet::calib {
namespace {

void add_f32(onnx::GraphProto* g, const std::string& name, std::vector<int64_t> dims, std::vector<float> v) {
  auto* t = g->add_initializer();
  t->set_name(name);
  t->set_data_type(onnx::TensorProto::FLOAT);
  for (int64_t d : dims) t->add_dims(d);
  for (float x : v) t->add_float_data(x);
}

onnx::NodeProto* add_node(onnx::GraphProto* g, const std::string& op, const std::string& name,
                          std::vector<std::string> in, std::string out) {
  auto* n = g->add_node();
  n->set_op_type(op);
  n->set_name(name);
  for (auto& s : in) n->add_input(s);
  n->add_output(out);
  return n;
}

void add_value(google::protobuf::RepeatedPtrField<onnx::ValueInfoProto>* list, const std::string& name) {
  auto* v = list->Add();
  v->set_name(name);
  auto* tt = v->mutable_type()->mutable_tensor_type();
  tt->set_elem_type(onnx::TensorProto::FLOAT);
  for (int64_t d : {1, 2, 4, 4}) tt->mutable_shape()->add_dim()->set_dim_value(d);
}

std::string residual_block(int64_t opset) {
  onnx::ModelProto m;
  m.set_ir_version(8);
  m.add_opset_import()->set_version(opset);
  auto* g = m.mutable_graph();
  g->set_name("block");
  add_value(g->mutable_input(), "x");
  add_value(g->mutable_output(), "y");
  add_f32(g, "W", {2, 2, 1, 1}, {9, 9, 9, 9});  // replaced by the plan's (folded) weights
  for (const char* p : {"bn.scale", "bn.B", "bn.mean", "bn.var"}) add_f32(g, p, {2}, {1, 1});
  add_node(g, "Conv", "conv", {"x", "W"}, "conv_out");
  add_node(g, "BatchNormalization", "bn", {"conv_out", "bn.scale", "bn.B", "bn.mean", "bn.var"}, "bn_out");
  add_node(g, "Add", "add", {"bn_out", "x"}, "sum");
  add_node(g, "Relu", "relu", {"sum"}, "y");
  std::string bytes;
  m.SerializeToString(&bytes);
  return bytes;
}

QdqConv plan() {
  QdqConv c;
  c.node = "conv";
  c.activation = "relu";
  c.w_shape = Shape{2, 2, 1, 1};
  c.weights = {1.f, -0.5f, 0.f, 0.f};  // row 1 all zero: scale 1
  c.bias = {0.3f, -0.2f};
  c.x = {0.02f, 128};
  c.y = {0.01f, 0};
  c.residual = true;
  c.r = c.x;  // the residual is x itself
  c.conv_out = {0.015f, 100};
  return c;
}

Expected<onnx::ModelProto> run(const std::string& src, const std::vector<QdqConv>& convs, QdqExportSummary* sum) {
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(src.data()), src.size());
  SYNET_ASSIGN_OR_RETURN(std::string out, qdq_onnx_bytes(bytes, convs, {}, sum));
  onnx::ModelProto m;
  if (!m.ParseFromString(out)) return Internal("unparseable output");
  return m;
}

const onnx::TensorProto* init(const onnx::ModelProto& m, const std::string& name) {
  for (const auto& t : m.graph().initializer())
    if (t.name() == name) return &t;
  return nullptr;
}

template <class T>
std::vector<T> raw(const onnx::TensorProto& t) {
  std::vector<T> v(t.raw_data().size() / sizeof(T));
  std::memcpy(v.data(), t.raw_data().data(), t.raw_data().size());
  return v;
}

const onnx::NodeProto* producer(const onnx::ModelProto& m, const std::string& t) {
  for (const auto& n : m.graph().node())
    for (const auto& o : n.output())
      if (o == t) return &n;
  return nullptr;
}

TEST(QdqExport, ResidualBlockByHand) {
  QdqExportSummary sum;
  auto m = run(residual_block(17), {plan()}, &sum);
  ASSERT_TRUE(m.ok()) << m.status().to_string();
  EXPECT_EQ(sum.convs, 1);
  EXPECT_EQ(sum.folded_batchnorm, 1);
  EXPECT_EQ(sum.qdq_pairs, 3);  // x (input and residual), the Conv's own output, y
  // Interface unchanged.
  ASSERT_EQ(m->graph().input_size(), 1);
  EXPECT_EQ(m->graph().input(0).name(), "x");
  EXPECT_EQ(m->graph().output(0).name(), "y");
  // BN gone, with its parameters and the old weights.
  for (const auto& n : m->graph().node()) EXPECT_NE(n.op_type(), "BatchNormalization");
  for (const char* dead : {"W", "bn.scale", "bn.B", "bn.mean", "bn.var"}) EXPECT_EQ(init(*m, dead), nullptr) << dead;
  // Weights: row 0 scale 1/127 -> 127, -63.5 -> -64 (half to even); row 1 all zero, scale 1.
  const auto* wq = init(*m, "conv_weight_int8");
  const auto* ws = init(*m, "conv_weight_scale");
  ASSERT_TRUE(wq && ws);
  EXPECT_EQ(wq->data_type(), onnx::TensorProto::INT8);
  EXPECT_EQ(raw<int8_t>(*wq), (std::vector<int8_t>{127, -64, 0, 0}));
  EXPECT_EQ(raw<float>(*ws), (std::vector<float>{1.f / 127.f, 1.f}));
  // Bias: 0.3 / (0.02 / 127) = 1905, -0.2 / (0.02 * 1) = -10.
  const auto* bq = init(*m, "conv_bias_int32");
  ASSERT_NE(bq, nullptr);
  EXPECT_EQ(bq->data_type(), onnx::TensorProto::INT32);
  EXPECT_EQ(raw<int32_t>(*bq), (std::vector<int32_t>{1905, -10}));
  // The Conv reads x through DQ, weights and bias through per-axis DQ, and
  // writes bn_out_float into a QuantizeLinear.
  const onnx::NodeProto* conv = nullptr;
  for (const auto& n : m->graph().node())
    if (n.op_type() == "Conv") conv = &n;
  ASSERT_NE(conv, nullptr);
  ASSERT_EQ(conv->input_size(), 3);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(producer(*m, conv->input(i))->op_type(), "DequantizeLinear") << i;
  EXPECT_EQ(conv->output(0), "bn_out_float");
  // The Add reads both inputs dequantized; y is made by a DQ (Relu writes y_float).
  const onnx::NodeProto* add = producer(*m, "sum");
  ASSERT_NE(add, nullptr);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(producer(*m, add->input(i))->op_type(), "DequantizeLinear") << i;
  EXPECT_EQ(producer(*m, "y")->op_type(), "DequantizeLinear");
  EXPECT_EQ(producer(*m, "y_float")->op_type(), "Relu");
  // The scales and zero points are ours.
  EXPECT_EQ(raw<float>(*init(*m, "y_scale")), (std::vector<float>{0.01f}));
  const auto* zp = init(*m, "bn_out_zero_point");  // the Conv's own output (BN folded: bn_out)
  ASSERT_NE(zp, nullptr);
  EXPECT_EQ(raw<uint8_t>(*zp), (std::vector<uint8_t>{100}));
}

TEST(QdqExport, RefusesOldOpsetAndUnknownNodes) {
  auto old = run(residual_block(12), {plan()}, nullptr);
  ASSERT_FALSE(old.ok());
  EXPECT_NE(old.status().message().find("opset >= 13"), std::string::npos) << old.status().to_string();
  QdqConv wrong = plan();
  wrong.node = "nope";
  auto missing = run(residual_block(17), {wrong}, nullptr);
  ASSERT_FALSE(missing.ok());
  EXPECT_NE(missing.status().message().find("no node 'nope'"), std::string::npos);
  QdqConv no_add = plan();
  no_add.activation = "clip";  // the graph has a Relu there
  auto mismatch = run(residual_block(17), {no_add}, nullptr);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("Clip"), std::string::npos);
}

}  // namespace
}  // namespace synet::calib
