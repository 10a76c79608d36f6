#include <cmath>
#include <limits>

#include "tensor_test_util.h"

namespace synet::testing {
namespace {

float naive(OpType op, float x) {
  switch (op) {
    case OpType::kRelu: return x > 0 ? x : 0;
    case OpType::kSigmoid: return 1.f / (1.f + std::exp(-x));
    case OpType::kHardSigmoid: return std::fmax(0.f, std::fmin(1.f, 0.2f * x + 0.5f));
    case OpType::kHardSwish: return x * std::fmax(0.f, std::fmin(1.f, x / 6.f + 0.5f));
    case OpType::kErf: return std::erf(x);
    case OpType::kSqrt: return std::sqrt(x);
    case OpType::kNeg: return -x;
    case OpType::kExp: return std::exp(x);
    case OpType::kTanh: return std::tanh(x);
    default: return 0;
  }
}

TEST(TensorUnary, FloatOpsMatchNaiveInPlaceAndThreaded) {
  std::mt19937 rng(5);
  ThreadPool pool(2);
  const OpType ops[] = {OpType::kRelu, OpType::kSigmoid, OpType::kHardSigmoid, OpType::kHardSwish, OpType::kErf,
                        OpType::kSqrt, OpType::kNeg,     OpType::kExp,         OpType::kTanh};
  for (OpType op : ops) {
    for (bool inplace : {false, true}) {
      auto x = random_floats(50000, rng, op == OpType::kSqrt ? 0.f : -8.f, 8.f);
      OpHarness h(op);
      h.input(Shape{5, 10000}, x);
      ASSERT_TRUE(h.def().inplace_ok);
      ASSERT_TRUE(h.run(&pool, inplace).ok());
      auto got = h.out<float>();
      for (size_t i = 0; i < x.size(); ++i)
        ASSERT_NEAR(got[i], naive(op, x[i]), 1e-6f * (1.f + std::fabs(naive(op, x[i])))) << op_type_name(op) << " x=" << x[i];
    }
  }
}

TEST(TensorUnary, HardSigmoidAttributesAndIntNeg) {
  OpHarness h(OpType::kHardSigmoid);
  h.input(Shape{3}, std::vector<float>{-1.f, 0.f, 1.f});
  h.node.set_attr_float("alpha", 0.5f);
  h.node.set_attr_float("beta", 0.25f);
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out<float>(), (std::vector<float>{0.f, 0.25f, 0.75f}));
  OpHarness n(OpType::kNeg);
  n.input(Shape{3}, std::vector<int64_t>{1, -2, std::numeric_limits<int64_t>::min()});
  ASSERT_TRUE(n.run().ok());
  EXPECT_EQ(n.out<int64_t>(), (std::vector<int64_t>{-1, 2, std::numeric_limits<int64_t>::min()}));
  OpHarness r(OpType::kRelu, "Relu_4");
  r.input(Shape{1}, std::vector<int64_t>{1});
  expect_error(r.infer(), StatusCode::kUnsupported, {"Relu_4", "int64"});
}

TEST(TensorUnary, ClipInputsAttributesAndDefaults) {
  const std::vector<float> x{-5.f, -1.f, 0.5f, 3.f, 9.f};
  OpHarness c(OpType::kClip);  // opset 11+: constant min, runtime max
  c.input(Shape{5}, x).constant(Shape{}, std::vector<float>{-1.f}).input(Shape{}, std::vector<float>{2.f});
  ASSERT_TRUE(c.run().ok());
  EXPECT_EQ(c.out<float>(), (std::vector<float>{-1.f, -1.f, 0.5f, 2.f, 2.f}));
  OpHarness only_max(OpType::kClip);
  only_max.input(Shape{5}, x).absent().constant(Shape{}, std::vector<float>{0.f});
  ASSERT_TRUE(only_max.run().ok());
  EXPECT_EQ(only_max.out<float>(), (std::vector<float>{-5.f, -1.f, 0.f, 0.f, 0.f}));
  OpHarness attrs(OpType::kClip);  // opset 6
  attrs.input(Shape{5}, x);
  attrs.node.set_attr_float("min", 0.f);
  attrs.node.set_attr_float("max", 6.f);
  ASSERT_TRUE(attrs.run().ok());
  EXPECT_EQ(attrs.out<float>(), (std::vector<float>{0.f, 0.f, 0.5f, 3.f, 6.f}));
  OpHarness ints(OpType::kClip);
  ints.input(Shape{4}, std::vector<int64_t>{-9, 0, 5, 100}).constant(Shape{1}, std::vector<int64_t>{-2});
  ASSERT_TRUE(ints.run(nullptr, /*inplace=*/true).ok());
  EXPECT_EQ(ints.out<int64_t>(), (std::vector<int64_t>{-2, 0, 5, 100}));
  OpHarness bad(OpType::kClip, "Clip_1");
  bad.input(Shape{5}, x).constant(Shape{2}, std::vector<float>{0.f, 1.f});
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Clip_1", "min", "scalar"});
}

TEST(TensorUnary, CastConversions) {
  OpHarness f2i(OpType::kCast);
  f2i.input(Shape{5}, std::vector<float>{1.7f, -1.7f, 3e10f, std::nanf(""), -3e10f});
  f2i.node.set_attr_int("to", 6);
  ASSERT_TRUE(f2i.run().ok());
  EXPECT_EQ(f2i.out_info().dtype, DType::kInt32);
  EXPECT_EQ(f2i.out<int32_t>(), (std::vector<int32_t>{1, -1, std::numeric_limits<int32_t>::max(), 0,
                                                      std::numeric_limits<int32_t>::min()}));
  OpHarness i2b(OpType::kCast);
  i2b.input(Shape{3}, std::vector<int64_t>{0, 5, -1});
  i2b.node.set_attr_int("to", 9);
  ASSERT_TRUE(i2b.run().ok());
  EXPECT_EQ(i2b.out<uint8_t>(), (std::vector<uint8_t>{0, 1, 1}));
  OpHarness b2f(OpType::kCast);
  b2f.input_bool(Shape{2}, {1, 0});
  b2f.node.set_attr_int("to", 1);
  ASSERT_TRUE(b2f.run().ok());
  EXPECT_EQ(b2f.out<float>(), (std::vector<float>{1.f, 0.f}));
  OpHarness i2u8(OpType::kCast);
  i2u8.input(Shape{2}, std::vector<int64_t>{257, -1});
  i2u8.node.set_attr_int("to", 2);
  ASSERT_TRUE(i2u8.run().ok());
  EXPECT_EQ(i2u8.out<uint8_t>(), (std::vector<uint8_t>{1, 255}));
  OpHarness bad(OpType::kCast, "Cast_5");
  bad.input(Shape{1}, std::vector<float>{1.f});
  bad.node.set_attr_int("to", 10);  // FLOAT16
  expect_error(bad.infer(), StatusCode::kUnsupported, {"Cast_5", "'to'", "10"});
}

TEST(TensorUnary, WhereBroadcastsAnyDtype) {
  OpHarness h(OpType::kWhere);
  h.input_bool(Shape{2, 1}, {1, 0}).input(Shape{3}, std::vector<int64_t>{1, 2, 3}).input(Shape{}, std::vector<int64_t>{-7});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().shape, (Shape{2, 3}));
  EXPECT_EQ(h.out<int64_t>(), (std::vector<int64_t>{1, 2, 3, -7, -7, -7}));
  OpHarness bad(OpType::kWhere, "Where_2");
  bad.input(Shape{1}, std::vector<float>{1.f}).input(Shape{1}, std::vector<float>{1.f}).input(Shape{1}, std::vector<float>{1.f});
  expect_error(bad.infer(), StatusCode::kUnsupported, {"Where_2", "condition", "bool"});
}

TEST(TensorUnary, ExpandBidirectional) {
  OpHarness h(OpType::kExpand);
  h.input(Shape{3, 1}, std::vector<float>{1.f, 2.f, 3.f}).constant(Shape{3}, std::vector<int64_t>{2, 1, 2});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().shape, (Shape{2, 3, 2}));
  EXPECT_EQ(h.out<float>(), (std::vector<float>{1, 1, 2, 2, 3, 3, 1, 1, 2, 2, 3, 3}));
  OpHarness bad(OpType::kExpand, "Expand_1");
  bad.input(Shape{3}, std::vector<float>(3)).constant(Shape{1}, std::vector<int64_t>{4});
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Expand_1", "broadcast"});
  OpHarness nonconst(OpType::kExpand, "Expand_2");
  nonconst.input(Shape{3}, std::vector<float>(3)).input(Shape{1}, std::vector<int64_t>{3});
  expect_error(nonconst.infer(), StatusCode::kUnsupported, {"Expand_2", "constant"});
}

TEST(TensorUnary, ShapeConstantOfShapeRange) {
  OpHarness s(OpType::kShape);
  s.input(Shape{2, 3, 4}, std::vector<uint8_t>(24), false, DType::kBool);
  ASSERT_TRUE(s.run().ok());
  EXPECT_EQ(s.out<int64_t>(), (std::vector<int64_t>{2, 3, 4}));
  OpHarness s15(OpType::kShape);
  s15.input(Shape{2, 3, 4}, std::vector<float>(24));
  s15.node.set_attr_int("start", -2);
  s15.node.set_attr_int("end", 100);
  ASSERT_TRUE(s15.run().ok());
  EXPECT_EQ(s15.out<int64_t>(), (std::vector<int64_t>{3, 4}));

  OpHarness c(OpType::kConstantOfShape);
  c.constant(Shape{2}, std::vector<int64_t>{2, 2});
  c.node.set_attr_int("value_dtype", static_cast<int64_t>(DType::kInt64));
  c.node.set_attr_int("value_int", -3);
  ASSERT_TRUE(c.run().ok());
  EXPECT_EQ(c.out<int64_t>(), (std::vector<int64_t>{-3, -3, -3, -3}));
  OpHarness cf(OpType::kConstantOfShape);
  cf.constant(Shape{1}, std::vector<int64_t>{3});
  cf.node.set_attr_float("value", 0.5f);
  ASSERT_TRUE(cf.run().ok());
  EXPECT_EQ(cf.out<float>(), (std::vector<float>{0.5f, 0.5f, 0.5f}));

  OpHarness r(OpType::kRange);
  r.constant(Shape{}, std::vector<int64_t>{10}).constant(Shape{}, std::vector<int64_t>{1}).constant(Shape{}, std::vector<int64_t>{-3});
  ASSERT_TRUE(r.run().ok());
  EXPECT_EQ(r.out<int64_t>(), (std::vector<int64_t>{10, 7, 4}));
  OpHarness rf(OpType::kRange);
  rf.constant(Shape{}, std::vector<float>{0.f}).constant(Shape{}, std::vector<float>{1.f}).constant(Shape{}, std::vector<float>{0.25f});
  ASSERT_TRUE(rf.run().ok());
  EXPECT_EQ(rf.out<float>(), (std::vector<float>{0.f, 0.25f, 0.5f, 0.75f}));
  OpHarness empty(OpType::kRange);
  empty.constant(Shape{}, std::vector<int32_t>{5}).constant(Shape{}, std::vector<int32_t>{1}).constant(Shape{}, std::vector<int32_t>{2});
  ASSERT_TRUE(empty.run().ok());
  EXPECT_EQ(empty.out_info().shape, (Shape{0}));
  OpHarness zero(OpType::kRange, "Range_0");
  zero.constant(Shape{}, std::vector<int64_t>{0}).constant(Shape{}, std::vector<int64_t>{5}).constant(Shape{}, std::vector<int64_t>{0});
  expect_error(zero.infer(), StatusCode::kInvalidModel, {"Range_0", "delta"});
}

}  // namespace
}  // namespace synet::testing
