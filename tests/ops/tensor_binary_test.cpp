#include <cmath>
#include <limits>

#include "tensor_test_util.h"

namespace synet::testing {
namespace {

// Naive numpy broadcasting: element of `in` feeding output multi-index `oidx`.
int64_t bcast_index(const std::vector<int64_t>& oidx, const Shape& out, const Shape& in) {
  int64_t off = 0, stride = 1;
  for (int d = in.rank - 1; d >= 0; --d) {
    const int od = d + out.rank - in.rank;
    const int64_t i = in[d] == 1 ? 0 : oidx[static_cast<size_t>(od)];
    off += i * stride;
    stride *= in[d];
  }
  return off;
}

Shape random_shape(std::mt19937& rng, int max_rank) {
  Shape s;
  s.rank = static_cast<int>(rng() % static_cast<unsigned>(max_rank + 1));
  for (int d = 0; d < s.rank; ++d) s[d] = 1 + static_cast<int64_t>(rng() % 4);
  return s;
}

// b derived from a: drop leading dims and set some dims to 1, then maybe swap.
void random_pair(std::mt19937& rng, Shape* a, Shape* b) {
  *a = random_shape(rng, 5);
  Shape t;
  const int drop = a->rank == 0 ? 0 : static_cast<int>(rng() % static_cast<unsigned>(a->rank + 1));
  for (int d = drop; d < a->rank; ++d) t[t.rank++] = (rng() % 3 == 0) ? 1 : (*a)[d];
  *b = t;
  if (rng() % 2) {
    // Also set some of a's dims to 1 where b is not 1 (bidirectional).
    for (int d = 0; d < a->rank; ++d) {
      const int bd = d - (a->rank - b->rank);
      if (bd >= 0 && (*b)[bd] != 1 && rng() % 3 == 0) (*a)[d] = 1;
    }
  }
  if (rng() % 2) std::swap(*a, *b);
}

TEST(TensorBinary, RandomBroadcastMatchesNaive) {
  std::mt19937 rng(42);
  ThreadPool pool(2);
  const OpType ops[] = {OpType::kAdd, OpType::kSub, OpType::kMul, OpType::kDiv};
  for (int iter = 0; iter < 300; ++iter) {
    Shape sa, sb;
    random_pair(rng, &sa, &sb);
    const OpType op = ops[iter % 4];
    auto a = random_floats(static_cast<size_t>(sa.numel()), rng);
    auto b = random_floats(static_cast<size_t>(sb.numel()), rng, 0.5f, 2.f);
    OpHarness h(op);
    h.input(sa, a).input(sb, b);
    ASSERT_TRUE(h.run(iter % 2 ? &pool : nullptr).ok()) << sa.to_string() << " vs " << sb.to_string();
    const Shape out = h.out_info().shape;
    auto got = h.out<float>();
    ASSERT_EQ(got.size(), static_cast<size_t>(out.numel()));
    for (int64_t i = 0; i < out.numel(); ++i) {
      const auto idx = unravel(i, out);
      const float x = a[static_cast<size_t>(bcast_index(idx, out, sa))];
      const float y = b[static_cast<size_t>(bcast_index(idx, out, sb))];
      const float want = op == OpType::kAdd ? x + y : op == OpType::kSub ? x - y : op == OpType::kMul ? x * y : x / y;
      ASSERT_EQ(got[static_cast<size_t>(i)], want) << sa.to_string() << " vs " << sb.to_string() << " at " << i;
    }
  }
}

TEST(TensorBinary, LargePerChannelAndScalarThreaded) {
  std::mt19937 rng(1);
  ThreadPool pool(2);
  const Shape sa{2, 16, 48, 48};
  auto a = random_floats(static_cast<size_t>(sa.numel()), rng);
  auto c = random_floats(16, rng);
  {
    OpHarness h(OpType::kMul);
    h.input(sa, a).input(Shape{16, 1, 1}, c);
    ASSERT_TRUE(h.run(&pool).ok());
    auto got = h.out<float>();
    for (int64_t i = 0; i < sa.numel(); ++i)
      ASSERT_EQ(got[static_cast<size_t>(i)], a[static_cast<size_t>(i)] * c[static_cast<size_t>((i / (48 * 48)) % 16)]);
  }
  {
    OpHarness h(OpType::kSub);
    h.input(Shape{}, std::vector<float>{1.5f}).input(sa, a);
    ASSERT_TRUE(h.run(&pool).ok());
    auto got = h.out<float>();
    for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(got[i], 1.5f - a[i]);
  }
}

TEST(TensorBinary, InPlaceOutputAliasesInput0) {
  std::mt19937 rng(3);
  auto a = random_floats(2 * 3 * 40000, rng);
  auto b = random_floats(3 * 40000, rng);
  ThreadPool pool(2);
  OpHarness h(OpType::kAdd);
  h.input(Shape{2, 3, 40000}, a).input(Shape{3, 40000}, b);
  ASSERT_TRUE(h.def().inplace_ok);
  ASSERT_TRUE(h.run(&pool, /*inplace=*/true).ok());
  auto got = h.out<float>();
  for (size_t i = 0; i < a.size(); ++i) ASSERT_EQ(got[i], a[i] + b[i % b.size()]);
}

TEST(TensorBinary, IntegerOps) {
  OpHarness add(OpType::kAdd);
  add.input(Shape{3}, std::vector<int64_t>{1, std::numeric_limits<int64_t>::max(), -5})
      .input(Shape{1}, std::vector<int64_t>{1});
  ASSERT_TRUE(add.run().ok());
  EXPECT_EQ(add.out<int64_t>(), (std::vector<int64_t>{2, std::numeric_limits<int64_t>::min(), -4}));

  OpHarness div(OpType::kDiv);
  div.input(Shape{2, 3}, std::vector<int32_t>{7, -7, 7, -7, std::numeric_limits<int32_t>::min(), 0})
      .input(Shape{2, 3}, std::vector<int32_t>{2, 2, -2, -2, -1, 5});
  ASSERT_TRUE(div.run().ok());
  EXPECT_EQ(div.out<int32_t>(), (std::vector<int32_t>{3, -3, -3, 3, std::numeric_limits<int32_t>::min(), 0}));
  EXPECT_EQ(div.out_info().dtype, DType::kInt32);

  OpHarness mul(OpType::kMul);
  mul.input(Shape{2}, std::vector<int32_t>{3, -4}).input(Shape{}, std::vector<int32_t>{5});
  ASSERT_TRUE(mul.run().ok());
  EXPECT_EQ(mul.out<int32_t>(), (std::vector<int32_t>{15, -20}));
}

TEST(TensorBinary, IntegerDivisionByZeroIsRuntimeError) {
  OpHarness h(OpType::kDiv, "Div_7");
  h.input(Shape{3}, std::vector<int64_t>{1, 2, 3}).input(Shape{3}, std::vector<int64_t>{1, 0, 1});
  expect_error(h.run(), StatusCode::kRuntimeError, {"Div_7", "division by zero"});
  // Float division by zero is IEEE inf, not an error.
  OpHarness f(OpType::kDiv);
  f.input(Shape{1}, std::vector<float>{1.f}).input(Shape{1}, std::vector<float>{0.f});
  ASSERT_TRUE(f.run().ok());
  EXPECT_TRUE(std::isinf(f.out<float>()[0]));
}

TEST(TensorBinary, EqualProducesBool) {
  OpHarness h(OpType::kEqual);
  h.input(Shape{2, 2}, std::vector<int64_t>{1, 2, 3, 4}).input(Shape{2}, std::vector<int64_t>{1, 4});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().dtype, DType::kBool);
  EXPECT_EQ(h.out<uint8_t>(), (std::vector<uint8_t>{1, 0, 0, 1}));
  OpHarness b(OpType::kEqual);
  b.input_bool(Shape{3}, {0, 1, 1}).input_bool(Shape{1}, {1});
  ASSERT_TRUE(b.run().ok());
  EXPECT_EQ(b.out<uint8_t>(), (std::vector<uint8_t>{0, 1, 1}));
}

TEST(TensorBinary, PowFloatAndIntExponent) {
  OpHarness h(OpType::kPow);
  h.input(Shape{3}, std::vector<float>{2.f, 3.f, 4.f}).input(Shape{}, std::vector<float>{0.5f});
  ASSERT_TRUE(h.run().ok());
  auto got = h.out<float>();
  EXPECT_FLOAT_EQ(got[0], std::sqrt(2.f));
  EXPECT_FLOAT_EQ(got[2], 2.f);
  OpHarness hi(OpType::kPow);
  hi.input(Shape{2}, std::vector<float>{2.f, -3.f}).input(Shape{2}, std::vector<int64_t>{3, 2});
  ASSERT_TRUE(hi.run().ok());
  EXPECT_EQ(hi.out<float>(), (std::vector<float>{8.f, 9.f}));
}

TEST(TensorBinary, Errors) {
  OpHarness bad(OpType::kAdd, "Add_3");
  bad.input(Shape{2, 3}, std::vector<float>(6)).input(Shape{4}, std::vector<float>(4));
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Add_3", "2x3", "4", "broadcast"});
  OpHarness mixed(OpType::kMul, "Mul_1");
  mixed.input(Shape{2}, std::vector<float>(2)).input(Shape{2}, std::vector<int64_t>(2));
  expect_error(mixed.infer(), StatusCode::kInvalidModel, {"Mul_1", "float32", "int64"});
  OpHarness attr(OpType::kAdd, "Add_9");
  attr.input(Shape{2}, std::vector<float>(2)).input(Shape{2}, std::vector<float>(2));
  attr.node.set_attr_int("broadcast", 1);
  expect_error(attr.infer(), StatusCode::kUnsupported, {"Add_9", "'broadcast'"});
  OpHarness ipow(OpType::kPow, "Pow_2");
  ipow.input(Shape{2}, std::vector<int64_t>(2)).input(Shape{2}, std::vector<int64_t>(2));
  expect_error(ipow.infer(), StatusCode::kUnsupported, {"Pow_2", "int64"});
}

}  // namespace
}  // namespace synet::testing
