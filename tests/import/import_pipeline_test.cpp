// End-to-end: ONNX -> import -> run, fused vs unfused. The importer's own
// constant folder is the interpreter: binding inputs as constants folds the
// whole graph into its outputs.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "convert.h"
#include "onnx_test_util.h"
#include "passes.h"

namespace synet {
namespace {

using testing::OnnxBuilder;
using testing::node_ops;
using testing::ops_available;

std::vector<float> random_floats(size_t n, uint32_t seed, float lo = -1.f, float hi = 1.f) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(lo, hi);
  std::vector<float> v(n);
  for (float& f : v) f = d(rng);
  return v;
}

std::vector<float> run_graph(Graph g, const std::vector<float>& input) {
  TensorInfo& t = g.tensors[static_cast<size_t>(g.inputs.at(0))];
  EXPECT_EQ(t.nbytes(), input.size() * sizeof(float));
  auto buf = std::make_shared<AlignedBuffer>(t.nbytes());
  std::memcpy(buf->data(), input.data(), t.nbytes());
  t.kind = TensorKind::kConstant;
  t.data = buf->data();
  g.storage.push_back(buf);
  g.inputs.clear();
  Status s = resolve_shapes_and_fold(g);
  EXPECT_TRUE(s.ok()) << s.to_string();
  EXPECT_TRUE(g.nodes.empty());
  const TensorInfo& out = g.tensors[static_cast<size_t>(g.outputs.at(0))];
  if (!out.is_constant()) return {};
  return std::vector<float>(out.as<float>(), out.as<float>() + out.shape.numel());
}

void expect_near(const std::vector<float>& a, const std::vector<float>& b, float tol) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], tol) << "at " << i;
}

ImportOptions unfused() {
  ImportOptions o;
  o.fuse = false;
  o.fold_batchnorm = false;
  return o;
}

TEST(ImportPipeline, ConvBatchNormAddReluFusesAndMatches) {
  if (!ops_available({OpType::kConv, OpType::kBatchNormalization, OpType::kAdd, OpType::kRelu}))
    GTEST_SKIP() << "ops not registered yet";
  OnnxBuilder b;
  b.input("x", {1, 2, 5, 5});
  b.init_f32("w", {2, 2, 3, 3}, random_floats(36, 1));
  b.init_f32("b", {2}, {0.1f, -0.2f});
  b.init_f32("s", {2}, {1.5f, 0.5f});
  b.init_f32("beta", {2}, {0.3f, -0.1f});
  b.init_f32("mean", {2}, {0.05f, -0.4f});
  b.init_f32("var", {2}, {0.8f, 2.0f});
  auto* conv = b.node("Conv", {"x", "w", "b"}, {"c"}, "conv");
  OnnxBuilder::attr_ints(conv, "pads", {1, 1, 1, 1});
  OnnxBuilder::attr_ints(conv, "kernel_shape", {3, 3});
  auto* bn = b.node("BatchNormalization", {"c", "s", "beta", "mean", "var"}, {"n"}, "bn");
  OnnxBuilder::attr_f(bn, "epsilon", 1e-3f);
  b.node("Add", {"n", "x"}, {"a"}, "add");
  b.node("Relu", {"a"}, {"y"}, "relu");
  b.output("y");

  auto fused = b.import();
  ASSERT_TRUE(fused.ok()) << fused.status().to_string();
  ASSERT_EQ(node_ops(*fused), std::vector<OpType>{OpType::kConv});
  EXPECT_EQ(fused->nodes[0].attr_string("activation", ""), "relu");
  ASSERT_EQ(fused->nodes[0].inputs.size(), 4u);
  EXPECT_EQ(fused->tensors[static_cast<size_t>(fused->nodes[0].inputs[3])].name, "x");

  auto plain = b.import(unfused());
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  EXPECT_EQ(plain->nodes.size(), 4u);
  const std::vector<float> x = random_floats(50, 2);
  expect_near(run_graph(std::move(*fused), x), run_graph(std::move(*plain), x), 1e-5f);
}

TEST(ImportPipeline, LayerNormAndGeluAreRecognised) {
  if (!ops_available({OpType::kReduceMean, OpType::kLayerNormalization, OpType::kGelu, OpType::kErf, OpType::kPow,
                      OpType::kSqrt}))
    GTEST_SKIP() << "ops not registered yet";
  OnnxBuilder b;
  const int64_t c = 8;
  b.input("x", {1, 3, c});
  auto mean = [&](const std::string& in, const std::string& out) {
    auto* n = b.node("ReduceMean", {in}, {out});
    OnnxBuilder::attr_ints(n, "axes", {-1});
  };
  mean("x", "m");
  b.node("Sub", {"x", "m"}, {"d"});
  b.scalar_f32("two", 2.f);
  b.node("Pow", {"d", "two"}, {"p"});
  mean("p", "v");
  b.scalar_f32("eps", 1e-5f);
  b.node("Add", {"v", "eps"}, {"ve"});
  b.node("Sqrt", {"ve"}, {"sd"});
  b.node("Div", {"d", "sd"}, {"nrm"});
  b.init_f32("gamma", {c}, random_floats(c, 3, 0.5f, 1.5f));
  b.init_f32("beta", {c}, random_floats(c, 4));
  b.node("Mul", {"nrm", "gamma"}, {"g"});
  b.node("Add", {"g", "beta"}, {"ln"}, "ln_out");
  // GELU on the LayerNorm output.
  b.scalar_f32("sqrt2", 1.4142135381698608f);
  b.scalar_f32("one", 1.f);
  b.scalar_f32("half", 0.5f);
  b.node("Div", {"ln", "sqrt2"}, {"q"});
  b.node("Erf", {"q"}, {"e"}, "gelu_erf");
  b.node("Add", {"e", "one"}, {"e1"});
  b.node("Mul", {"ln", "e1"}, {"xm"});
  b.node("Mul", {"xm", "half"}, {"y"});
  b.output("y");

  auto fused = b.import();
  ASSERT_TRUE(fused.ok()) << fused.status().to_string();
  EXPECT_EQ(node_ops(*fused), (std::vector<OpType>{OpType::kLayerNormalization, OpType::kGelu}));
  auto plain = b.import(unfused());
  ASSERT_TRUE(plain.ok()) << plain.status().to_string();
  EXPECT_EQ(plain->nodes.size(), 14u);
  const std::vector<float> x = random_floats(3 * c, 5, -3.f, 3.f);
  expect_near(run_graph(std::move(*fused), x), run_graph(std::move(*plain), x), 1e-4f);
}

TEST(ImportPipeline, LegacySoftmaxGetsFlattenAttr) {
  if (!ops_available({OpType::kSoftmax})) GTEST_SKIP() << "Softmax not registered yet";
  for (int64_t opset : {11, 13}) {
    OnnxBuilder b(opset);
    b.input("x", {2, 3});
    b.node("Softmax", {"x"}, {"y"});
    b.output("y");
    auto g = b.import();
    ASSERT_TRUE(g.ok()) << g.status().to_string();
    EXPECT_EQ(g->nodes[0].attr_int("legacy_axis_flatten", 0), opset < 13 ? 1 : 0);
  }
}

class ImportFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) /
           ("synet_import_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& bytes) {
    std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::filesystem::path dir_;
};

OnnxBuilder external_model(const std::string& location) {
  OnnxBuilder b;
  b.input("x", {4});
  auto* t = b.graph()->add_initializer();
  t->set_name("w");
  t->set_data_type(onnx::TensorProto::FLOAT);
  t->add_dims(4);
  t->set_data_location(onnx::TensorProto::EXTERNAL);
  auto* kv = t->add_external_data();
  kv->set_key("location");
  kv->set_value(location);
  kv = t->add_external_data();
  kv->set_key("offset");
  kv->set_value("4");
  b.node("Add", {"x", "w"}, {"y"});
  b.output("y");
  return b;
}

TEST_F(ImportFiles, ExternalDataRelativeToModel) {
  const float w[5] = {0.f, 1.f, 2.f, 3.f, 4.f};  // offset 4 skips the first
  write("weights.bin", std::string(reinterpret_cast<const char*>(w), sizeof(w)));
  OnnxBuilder b = external_model("weights.bin");
  auto g = import_onnx_file(write("m.onnx", b.bytes()), {});
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  const TensorInfo& wt = g->tensors[static_cast<size_t>(g->nodes[0].inputs[1])];
  EXPECT_EQ(wt.as<float>()[0], 1.f);
  EXPECT_EQ(wt.as<float>()[3], 4.f);
  EXPECT_EQ(g->metadata_value("source"), "m.onnx");

  auto from_bytes = b.import();
  ASSERT_FALSE(from_bytes.ok());
  EXPECT_EQ(from_bytes.status().code(), StatusCode::kUnsupported);
  EXPECT_NE(from_bytes.status().message().find("initializer 'w'"), std::string::npos);

  auto escape = import_onnx_file(write("bad.onnx", external_model("../etc/passwd").bytes()), {});
  ASSERT_FALSE(escape.ok());
  EXPECT_NE(escape.status().message().find("inside the model's directory"), std::string::npos);

  auto short_file = import_onnx_file(write("short.onnx", external_model("m.onnx").bytes()), {});
  (void)short_file;  // whatever m.onnx's size, no crash
  auto missing = import_onnx_file(write("missing.onnx", external_model("nope.bin").bytes()), {});
  EXPECT_EQ(missing.status().code(), StatusCode::kIoError);
}

TEST_F(ImportFiles, MissingFileIsIoError) {
  auto g = import_onnx_file((dir_ / "does_not_exist.onnx").string(), {});
  EXPECT_EQ(g.status().code(), StatusCode::kIoError);
}

TEST_F(ImportFiles, ConvertWritesDeployFile) {
  OnnxBuilder b;
  b.input("x", {1, 4});
  b.node("Relu", {"x"}, {"y"});
  b.output("y");
  const std::string out = (dir_ / "m.synet").string();
  std::string summary;
  Status s = convert_onnx_to_synet(write("m.onnx", b.bytes()), out, {}, &summary);
  ASSERT_TRUE(s.ok()) << s.to_string();
  EXPECT_TRUE(std::filesystem::exists(out));
  EXPECT_GT(std::filesystem::file_size(out), 0u);
  EXPECT_NE(summary.find("1 nodes (Relu x1)"), std::string::npos) << summary;
  EXPECT_NE(summary.find("x: float32 1x4"), std::string::npos) << summary;
}

TEST(ImportLarge, ModelPast64MiBParses) {
  // Past protobuf's historical 64 MiB default limit; in memory, to stay fast.
  OnnxBuilder b;
  const int64_t n = 17'000'000;  // 68 MB of weights
  b.input("x", {1});
  auto* t = b.graph()->add_initializer();
  t->set_name("w");
  t->set_data_type(onnx::TensorProto::FLOAT);
  t->add_dims(n);
  t->mutable_raw_data()->assign(static_cast<size_t>(n) * 4, '\0');
  b.node("Add", {"x", "w"}, {"y"});
  b.output("y");
  const std::string bytes = b.bytes();
  b.graph()->Clear();
  auto g = import_onnx_bytes(
      std::span<const std::byte>(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()), {});
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->outputs[0])].shape, (Shape{n}));
}

}  // namespace
}  // namespace synet
