#include <gtest/gtest.h>

#include "onnx_test_util.h"

namespace synet {
namespace {

using testing::OnnxBuilder;

bool has(const Status& s, const std::string& text) { return s.message().find(text) != std::string::npos; }

std::vector<std::string> op_names(const Graph& g) {
  std::vector<std::string> r;
  for (const Node& n : g.nodes) r.push_back(op_type_name(n.op));
  return r;
}

TEST(ImportBasic, ReluModelWithMetadata) {
  OnnxBuilder b;
  b.input("x", {1, 3, 4, 4});
  b.node("Relu", {"x"}, {"y"}, "relu0");
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(g->nodes.size(), 1u);
  EXPECT_EQ(g->nodes[0].name, "relu0");
  EXPECT_EQ(g->nodes[0].op, OpType::kRelu);
  ASSERT_EQ(g->inputs.size(), 1u);
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->inputs[0])].kind, TensorKind::kInput);
  const TensorInfo& y = g->tensors[static_cast<size_t>(g->outputs[0])];
  EXPECT_EQ(y.name, "y");
  EXPECT_EQ(y.shape, (Shape{1, 3, 4, 4}));
  EXPECT_EQ(y.dtype, DType::kFloat32);
  EXPECT_EQ(g->metadata_value("onnx_opset"), "13");
  EXPECT_EQ(g->metadata_value("producer"), "synet-test");
  EXPECT_EQ(g->metadata_value("inputs"), "x");
  EXPECT_EQ(g->metadata_value("outputs"), "y");
}

TEST(ImportBasic, SymbolicDimNeedsInputShape) {
  OnnxBuilder b;
  b.input("image", {-1, 3, 4, 4});
  b.node("Relu", {"image"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(has(g.status(), "--input image:")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "Nx3x4x4")) << g.status().message();

  ImportOptions opt;
  ASSERT_TRUE(parse_input_shape_arg("image:2x3x4x4", &opt).ok());
  auto g2 = b.import(opt);
  ASSERT_TRUE(g2.ok()) << g2.status().to_string();
  EXPECT_EQ(g2->tensors[static_cast<size_t>(g2->outputs[0])].shape, (Shape{2, 3, 4, 4}));
}

TEST(ImportBasic, InputShapeOptionMustNameRealInputWithSameRank) {
  OnnxBuilder b;
  b.input("x", {1, 3});
  b.init_f32("w", {1, 3}, {1, 2, 3});
  b.input("w", {1, 3});  // an initializer listed as input is a constant
  b.node("Add", {"x", "w"}, {"y"});
  b.output("y");
  ImportOptions opt;
  opt.input_shapes = {{"w", Shape{1, 3}}};
  auto g = b.import(opt);
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "no input of that name (its inputs: 'x')")) << g.status().message();
  opt.input_shapes = {{"x", Shape{3}}};
  g = b.import(opt);
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "rank 1")) << g.status().message();
  g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(g->inputs.size(), 1u);
  EXPECT_TRUE(g->tensors[static_cast<size_t>(g->nodes[0].inputs[1])].is_constant());
}

TEST(ImportBasic, HugeInputDimsAreRejected) {
  OnnxBuilder b;
  b.input("x", {int64_t{1} << 40, int64_t{1} << 40});
  b.node("Relu", {"x"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "input 'x': shape")) << g.status().message();
}

TEST(ImportBasic, OpsetOutsideRangeIsRejected) {
  for (int64_t opset : {10, 18}) {
    OnnxBuilder b(opset);
    b.input("x", {1});
    b.node("Relu", {"x"}, {"y"});
    b.output("y");
    auto g = b.import();
    ASSERT_FALSE(g.ok());
    EXPECT_EQ(g.status().code(), StatusCode::kUnsupported);
    EXPECT_TRUE(has(g.status(), "opset " + std::to_string(opset))) << g.status().message();
  }
}

TEST(ImportBasic, AllUnsupportedOpsAreReportedTogether) {
  OnnxBuilder b;
  b.input("x", {1, 4});
  b.node("NonMaxSuppression", {"x"}, {"a"}, "nms");
  b.node("Relu", {"a"}, {"b"});
  b.node("TopK", {"b"}, {"c"}, "topk");
  auto* custom = b.node("FusedThing", {"c"}, {"d"}, "custom");
  custom->set_domain("com.microsoft");
  b.output("d");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kUnsupported);
  EXPECT_TRUE(has(g.status(), "node 'nms' (op 'NonMaxSuppression', opset 13): operator not supported"))
      << g.status().message();
  EXPECT_TRUE(has(g.status(), "node 'topk' (op 'TopK', opset 13)")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "domain 'com.microsoft'")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "FusedThing")) << g.status().message();
}

TEST(ImportBasic, UnknownAttributeNamesNodeOpAttributeAndOpset) {
  OnnxBuilder b(17);
  b.input("x", {1, 4});
  auto* relu = b.node("Relu", {"x"}, {"y"}, "my_relu");
  auto* a = relu->add_attribute();
  a->set_name("foo");
  a->set_type(onnx::AttributeProto::INT);
  a->set_i(3);
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kUnsupported);
  for (const char* part : {"my_relu", "Relu", "'foo'", "opset 17"})
    EXPECT_TRUE(has(g.status(), part)) << part << " missing from: " << g.status().message();
}

TEST(ImportBasic, UnsupportedInitializerDtypeNamesInitializer) {
  OnnxBuilder b;
  b.input("x", {2});
  auto* t = b.graph()->add_initializer();
  t->set_name("half_w");
  t->set_data_type(onnx::TensorProto::FLOAT16);
  t->add_dims(2);
  t->set_raw_data(std::string(4, '\0'));
  b.node("Add", {"x", "half_w"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kUnsupported);
  EXPECT_TRUE(has(g.status(), "initializer 'half_w'")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "FLOAT16")) << g.status().message();
}

TEST(ImportBasic, RawDataSizeMismatchIsInvalid) {
  OnnxBuilder b;
  b.input("x", {3});
  auto* t = b.init_f32("w", {3}, {1, 2});
  (void)t;
  b.node("Add", {"x", "w"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidModel);
  EXPECT_TRUE(has(g.status(), "initializer 'w': raw_data has 8 bytes")) << g.status().message();
}

TEST(ImportBasic, TypedFieldsAndConstantNodesFold) {
  OnnxBuilder b;
  b.input("x", {1, 3});
  b.init_f32("w", {3}, {1.f, 2.f, 3.f}, /*raw=*/false);
  auto* c = b.node("Constant", {}, {"two"});
  OnnxBuilder::attr_f(c, "value_float", 2.f);
  b.node("Mul", {"w", "two"}, {"w2"});  // constant * constant: folded
  b.node("Add", {"x", "w2"}, {"y"}, "add");
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(op_names(*g), std::vector<std::string>{"Add"});
  const TensorInfo& w2 = g->tensors[static_cast<size_t>(g->nodes[0].inputs[1])];
  ASSERT_TRUE(w2.is_constant());
  EXPECT_EQ(w2.as<float>()[0], 2.f);
  EXPECT_EQ(w2.as<float>()[2], 6.f);
  // Only the live constant (and its storage) survives dead-code elimination.
  EXPECT_EQ(g->tensors.size(), 3u);
  EXPECT_EQ(g->storage.size(), 1u);
}

TEST(ImportBasic, ShapeGlueIsFoldedAway) {
  // torch.flatten(x, 1) as older exporters emit it.
  OnnxBuilder b;
  b.input("x", {2, 3, 4});
  b.node("Shape", {"x"}, {"s"});
  b.init_i64("zero", {}, {0});
  auto* gather = b.node("Gather", {"s", "zero"}, {"n"});
  OnnxBuilder::attr_i(gather, "axis", 0);
  auto* unsq = b.node("Unsqueeze", {"n", "axes0"}, {"n1"});
  (void)unsq;
  b.init_i64("axes0", {1}, {0});
  b.init_i64("minus1", {1}, {-1});
  auto* concat = b.node("Concat", {"n1", "minus1"}, {"shape"});
  OnnxBuilder::attr_i(concat, "axis", 0);
  b.node("Reshape", {"x", "shape"}, {"y"}, "reshape");
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(op_names(*g), std::vector<std::string>{"Reshape"});
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->outputs[0])].shape, (Shape{2, 12}));
}

TEST(ImportBasic, OutOfOrderNodesAreSorted) {
  OnnxBuilder b;
  b.input("x", {4});
  b.node("Sigmoid", {"a"}, {"y"}, "second");
  b.node("Relu", {"x"}, {"a"}, "first");
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  ASSERT_EQ(g->nodes.size(), 2u);
  EXPECT_EQ(g->nodes[0].name, "first");
  EXPECT_EQ(g->nodes[1].name, "second");
}

TEST(ImportBasic, CycleIsAnError) {
  OnnxBuilder b;
  b.input("x", {4});
  b.node("Add", {"x", "b"}, {"a"}, "n1");
  b.node("Relu", {"a"}, {"b"}, "n2");
  b.output("b");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "cycle")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "'n1'")) << g.status().message();
}

TEST(ImportBasic, MissingInputIsAnError) {
  OnnxBuilder b;
  b.input("x", {4});
  b.node("Add", {"x", "nowhere"}, {"y"}, "add");
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_EQ(g.status().code(), StatusCode::kInvalidModel);
  EXPECT_TRUE(has(g.status(), "node 'add' (op 'Add', opset 13): input 'nowhere' is not produced")) << g.status().message();
}

TEST(ImportBasic, DuplicateProducerIsAnError) {
  OnnxBuilder b;
  b.input("x", {4});
  b.node("Relu", {"x"}, {"y"}, "r1");
  b.node("Sigmoid", {"x"}, {"y"}, "r2");
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "node 'r2'")) << g.status().message();
  EXPECT_TRUE(has(g.status(), "already produced")) << g.status().message();
}

TEST(ImportBasic, ShapeMismatchNamesTheNode) {
  OnnxBuilder b;
  b.input("x", {1, 3});
  b.input("z", {1, 4});
  b.node("Add", {"x", "z"}, {"y"}, "bad_add");
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "bad_add")) << g.status().message();
}

TEST(ImportBasic, DeclaredOutputShapeMustMatch) {
  OnnxBuilder b;
  b.input("x", {1, 3});
  b.node("Relu", {"x"}, {"y"});
  b.output("y", {1, 5}, onnx::TensorProto::FLOAT, /*with_shape=*/true);
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "declares shape 1x5 but the graph computes 1x3")) << g.status().message();
}

TEST(ImportBasic, GarbageAndTruncatedBytesAreErrors) {
  OnnxBuilder b;
  b.input("x", {1, 3, 8, 8});
  b.init_f32("w", {4, 3, 3, 3}, std::vector<float>(108, 0.5f));
  b.node("Conv", {"x", "w"}, {"y"});
  b.output("y");
  const std::string good = b.bytes();
  auto import = [](const std::string& s) {
    return import_onnx_bytes(std::span<const std::byte>(reinterpret_cast<const std::byte*>(s.data()), s.size()), {});
  };
  EXPECT_FALSE(import("").ok());
  EXPECT_EQ(import("this is not an onnx file at all").status().code(), StatusCode::kInvalidModel);
  std::string garbage(1000, '\0');
  for (size_t i = 0; i < garbage.size(); ++i) garbage[i] = static_cast<char>((i * 7919u) >> 3);
  EXPECT_FALSE(import(garbage).ok());
  // Every truncation point must fail cleanly (or, rarely, parse a prefix
  // that is itself a valid model; it must never crash).
  for (size_t len = 1; len < good.size(); len += 7) {
    auto g = import(good.substr(0, len));
    if (!g.ok()) {
      EXPECT_FALSE(g.status().message().empty());
    }
  }
  // Flipped bytes: errors, not crashes.
  for (size_t pos = 0; pos < good.size(); pos += 13) {
    std::string bad = good;
    bad[pos] = static_cast<char>(bad[pos] ^ 0x5a);
    (void)import(bad);
  }
}

TEST(ImportBasic, DropoutIsRemovedUnlessMaskIsUsed) {
  OnnxBuilder b;
  b.input("x", {1, 4});
  b.node("Dropout", {"x"}, {"d"}, "drop");
  b.node("Relu", {"d"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(op_names(*g), std::vector<std::string>{"Relu"});

  OnnxBuilder m;
  m.input("x", {1, 4});
  m.node("Dropout", {"x"}, {"d", "mask"}, "drop");
  m.output("d");
  m.output("mask", {}, onnx::TensorProto::BOOL);
  auto gm = m.import();
  ASSERT_FALSE(gm.ok());
  EXPECT_EQ(gm.status().code(), StatusCode::kUnsupported);
  EXPECT_TRUE(has(gm.status(), "node 'drop'")) << gm.status().message();
  EXPECT_TRUE(has(gm.status(), "mask")) << gm.status().message();
}

TEST(ImportBasic, IdentityFeedingGraphOutputKeepsOutputName) {
  OnnxBuilder b;
  b.input("x", {1, 4});
  b.node("Relu", {"x"}, {"r"});
  b.node("Identity", {"r"}, {"out"});
  b.node("Identity", {"x"}, {"copy"});  // graph input -> graph output: must stay
  b.output("out");
  b.output("copy");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(op_names(*g), (std::vector<std::string>{"Relu", "Identity"}));
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->nodes[0].outputs[0])].name, "out");
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->outputs[1])].name, "copy");
}

TEST(ImportBasic, ZeroPadIsRemovedAndARealPadStays) {
  OnnxBuilder b;
  b.input("x", {1, 2, 3, 4});
  b.init_i64("zeros", {8}, {0, 0, 0, 0, 0, 0, 0, 0});
  b.init_i64("ones", {8}, {0, 0, 1, 1, 0, 0, 1, 1});
  b.node("Pad", {"x", "zeros"}, {"same"});
  b.node("Relu", {"same"}, {"r"});
  b.node("Pad", {"r", "ones"}, {"y"});
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(op_names(*g), (std::vector<std::string>{"Relu", "Pad"}));
  EXPECT_EQ(g->nodes[0].inputs[0], g->inputs[0]);
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->outputs[0])].shape.to_string(), "1x2x5x6");
}

// A Transpose that only moves size-1 axes is a Reshape (aliased, no copy);
// one that reorders two longer axes stays a Transpose. Both outputs keep the
// values a Transpose gives (the second input feeds the data through).
TEST(ImportBasic, TransposeOfSize1AxesBecomesReshape) {
  OnnxBuilder b;
  b.input("x", {1, 5, 3});
  auto* t1 = b.node("Transpose", {"x"}, {"t"});
  OnnxBuilder::attr_ints(t1, "perm", {1, 0, 2});  // [5, 1, 3]: the 1 moves, 5 and 3 keep their order
  b.node("Relu", {"t"}, {"r"});
  auto* t2 = b.node("Transpose", {"r"}, {"y"});
  OnnxBuilder::attr_ints(t2, "perm", {2, 1, 0});  // [3, 1, 5]: 5 and 3 swap
  b.output("y");
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  EXPECT_EQ(op_names(*g), (std::vector<std::string>{"Reshape", "Relu", "Transpose"}));
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->nodes[0].outputs[0])].shape.to_string(), "5x1x3");
  EXPECT_EQ(g->tensors[static_cast<size_t>(g->outputs[0])].shape.to_string(), "3x1x5");
}

TEST(ImportBasic, ConstantOfShapeValueBecomesScalarAttrs) {
  OnnxBuilder b;
  b.input("x", {2, 3});
  b.node("Shape", {"x"}, {"s"});
  auto* cos = b.node("ConstantOfShape", {"s"}, {"ones"}, "cos");
  auto* a = cos->add_attribute();
  a->set_name("value");
  a->set_type(onnx::AttributeProto::TENSOR);
  a->mutable_t()->set_data_type(onnx::TensorProto::INT64);
  a->mutable_t()->add_dims(1);
  a->mutable_t()->add_int64_data(7);
  b.output("ones", {}, onnx::TensorProto::INT64);
  auto g = b.import();
  ASSERT_TRUE(g.ok()) << g.status().to_string();
  // Fully folded: the output is a constant of sevens.
  EXPECT_TRUE(g->nodes.empty());
  const TensorInfo& out = g->tensors[static_cast<size_t>(g->outputs[0])];
  ASSERT_TRUE(out.is_constant());
  EXPECT_EQ(out.dtype, DType::kInt64);
  EXPECT_EQ(out.shape, (Shape{2, 3}));
  EXPECT_EQ(out.as<int64_t>()[5], 7);
}

TEST(ImportBasic, GraphAttributeIsUnsupported) {
  OnnxBuilder b;
  b.input("x", {1});
  auto* n = b.node("Relu", {"x"}, {"y"}, "r");
  auto* a = n->add_attribute();
  a->set_name("body");
  a->set_type(onnx::AttributeProto::GRAPH);
  b.output("y");
  auto g = b.import();
  ASSERT_FALSE(g.ok());
  EXPECT_TRUE(has(g.status(), "node 'r' (op 'Relu', opset 13): attribute 'body' of type GRAPH")) << g.status().message();
}

}  // namespace
}  // namespace synet
