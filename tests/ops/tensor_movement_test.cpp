#include <algorithm>
#include <numeric>

#include "tensor_test_util.h"

namespace synet::testing {
namespace {

std::vector<float> iota_f(int64_t n) {
  std::vector<float> v(static_cast<size_t>(n));
  std::iota(v.begin(), v.end(), 0.f);
  return v;
}

TEST(TensorTranspose, RandomPermsMatchNaive) {
  std::mt19937 rng(11);
  ThreadPool pool(2);
  for (int iter = 0; iter < 100; ++iter) {
    Shape in;
    in.rank = 1 + static_cast<int>(rng() % 6);
    for (int d = 0; d < in.rank; ++d) in[d] = 1 + static_cast<int64_t>(rng() % 4);
    if (iter == 0) in = Shape{4, 64, 64, 8};  // big enough to go parallel
    std::vector<int64_t> perm(static_cast<size_t>(in.rank));
    std::iota(perm.begin(), perm.end(), 0);
    std::shuffle(perm.begin(), perm.end(), rng);
    const bool use_i64 = iter % 3 == 0;
    auto x = iota_f(in.numel());
    OpHarness h(OpType::kTranspose);
    if (use_i64) {
      std::vector<int64_t> xi(x.begin(), x.end());
      h.input(in, xi);
    } else {
      h.input(in, x);
    }
    h.node.set_attr_ints("perm", perm);
    ASSERT_TRUE(h.run(&pool).ok());
    const Shape out = h.out_info().shape;
    const auto in_st = strides_of(in);
    const auto got_f = use_i64 ? std::vector<float>{} : h.out<float>();
    const auto got_i = use_i64 ? h.out<int64_t>() : std::vector<int64_t>{};
    for (int64_t i = 0; i < out.numel(); ++i) {
      const auto oi = unravel(i, out);
      int64_t src = 0;
      for (int d = 0; d < out.rank; ++d) src += oi[static_cast<size_t>(d)] * in_st[static_cast<size_t>(perm[static_cast<size_t>(d)])];
      if (use_i64) ASSERT_EQ(got_i[static_cast<size_t>(i)], src);
      else ASSERT_EQ(got_f[static_cast<size_t>(i)], static_cast<float>(src));
    }
  }
}

TEST(TensorTranspose, DefaultReversesAndBadPermFails) {
  OpHarness h(OpType::kTranspose);
  h.input(Shape{2, 3}, iota_f(6));
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().shape, (Shape{3, 2}));
  EXPECT_EQ(h.out<float>(), (std::vector<float>{0, 3, 1, 4, 2, 5}));
  OpHarness bad(OpType::kTranspose, "Transpose_8");
  bad.input(Shape{2, 3, 4}, iota_f(24));
  bad.node.set_attr_ints("perm", {0, 2, 2});
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Transpose_8", "'perm'", "permutation"});
}

// Reference slice: clamp per ONNX spec, then walk element by element.
std::vector<int64_t> naive_slice_axis(int64_t dim, int64_t start, int64_t end, int64_t step) {
  if (start < 0) start += dim;
  if (end < 0) end += dim;
  if (step > 0) {
    start = std::clamp<int64_t>(start, 0, dim);
    end = std::clamp<int64_t>(end, 0, dim);
  } else {
    start = std::clamp<int64_t>(start, 0, dim - 1);
    end = std::clamp<int64_t>(end, -1, dim - 1);
  }
  std::vector<int64_t> idx;
  for (int64_t i = start; step > 0 ? i < end : i > end; i += step) {
    idx.push_back(i);
    if (step > 0 ? i > INT64_MAX - step : i < INT64_MIN - step) break;  // next step would overflow
  }
  return idx;
}

TEST(TensorSlice, RandomMatchesNaiveWithNegativeStepsAndClamping) {
  std::mt19937 rng(7);
  const int64_t edge[] = {-100, -6, -5, -4, -1, 0, 1, 3, 4, 5, 6, 100, INT64_MAX, INT64_MIN};
  for (int iter = 0; iter < 300; ++iter) {
    const Shape in{1 + static_cast<int64_t>(rng() % 5), 1 + static_cast<int64_t>(rng() % 5), 1 + static_cast<int64_t>(rng() % 5)};
    std::vector<int64_t> starts, ends, axes, steps;
    std::vector<std::vector<int64_t>> picks(3);
    for (int d = 0; d < 3; ++d) picks[static_cast<size_t>(d)] = naive_slice_axis(in[d], 0, in[d], 1);
    for (int d = 0; d < 3; ++d) {
      if (rng() % 3 == 0) continue;
      const int64_t s = edge[rng() % 14], e = edge[rng() % 14];
      int64_t st = static_cast<int64_t>(rng() % 3) + 1;
      if (rng() % 2) st = -st;
      if (rng() % 10 == 0) st = st > 0 ? INT64_MAX : INT64_MIN;
      starts.push_back(s);
      ends.push_back(e);
      axes.push_back(rng() % 2 ? d : d - 3);
      steps.push_back(st);
      picks[static_cast<size_t>(d)] = naive_slice_axis(in[d], s, e, st);
    }
    if (starts.empty()) continue;
    const int64_t n = static_cast<int64_t>(starts.size());
    OpHarness h(OpType::kSlice);
    h.input(in, iota_f(in.numel()))
        .constant(Shape{n}, starts)
        .constant(Shape{n}, ends)
        .constant(Shape{n}, axes)
        .constant(Shape{n}, steps);
    ASSERT_TRUE(h.run().ok());
    const Shape out = h.out_info().shape;
    for (int d = 0; d < 3; ++d) ASSERT_EQ(out[d], static_cast<int64_t>(picks[static_cast<size_t>(d)].size())) << iter;
    const auto got = h.out<float>();
    size_t k = 0;
    for (int64_t a : picks[0])
      for (int64_t b : picks[1])
        for (int64_t c : picks[2]) ASSERT_EQ(got[k++], static_cast<float>((a * in[1] + b) * in[2] + c));
  }
}

TEST(TensorSlice, HandValuesAndErrors) {
  OpHarness rev(OpType::kSlice);  // x[::-1] with default axes/steps via int32 inputs
  rev.input(Shape{5}, iota_f(5))
      .constant(Shape{1}, std::vector<int32_t>{-1})
      .constant(Shape{1}, std::vector<int32_t>{-100})
      .absent()
      .constant(Shape{1}, std::vector<int32_t>{-2});
  ASSERT_TRUE(rev.run().ok());
  EXPECT_EQ(rev.out<float>(), (std::vector<float>{4, 2, 0}));
  OpHarness zero(OpType::kSlice, "Slice_3");
  zero.input(Shape{5}, iota_f(5))
      .constant(Shape{1}, std::vector<int64_t>{0})
      .constant(Shape{1}, std::vector<int64_t>{5})
      .absent()
      .constant(Shape{1}, std::vector<int64_t>{0});
  expect_error(zero.infer(), StatusCode::kInvalidModel, {"Slice_3", "steps", "0"});
  OpHarness ax(OpType::kSlice, "Slice_4");
  ax.input(Shape{5}, iota_f(5))
      .constant(Shape{1}, std::vector<int64_t>{0})
      .constant(Shape{1}, std::vector<int64_t>{5})
      .constant(Shape{1}, std::vector<int64_t>{1});
  expect_error(ax.infer(), StatusCode::kInvalidModel, {"Slice_4", "axes[0]", "1"});
}

TEST(TensorGather, AxesNegativeIndicesAndRanges) {
  OpHarness h(OpType::kGather);
  h.input(Shape{3, 2}, iota_f(6)).input(Shape{2, 2}, std::vector<int64_t>{0, -1, 2, 1});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().shape, (Shape{2, 2, 2}));
  EXPECT_EQ(h.out<float>(), (std::vector<float>{0, 1, 4, 5, 4, 5, 2, 3}));
  OpHarness a1(OpType::kGather);
  a1.input(Shape{2, 3}, std::vector<int64_t>{0, 1, 2, 3, 4, 5}).constant(Shape{}, std::vector<int32_t>{-1});
  a1.node.set_attr_int("axis", -1);
  ASSERT_TRUE(a1.run().ok());
  EXPECT_EQ(a1.out_info().shape, (Shape{2}));
  EXPECT_EQ(a1.out<int64_t>(), (std::vector<int64_t>{2, 5}));
}

TEST(TensorGather, OutOfRangeIndexIsAnErrorNotARead) {
  OpHarness h(OpType::kGather, "Gather_5");
  h.input(Shape{3, 2}, iota_f(6)).input(Shape{2}, std::vector<int64_t>{1, 3});
  expect_error(h.run(), StatusCode::kRuntimeError, {"Gather_5", "index 3", "position 1"});
  OpHarness neg(OpType::kGather, "Gather_6");
  neg.input(Shape{3, 2}, iota_f(6)).input(Shape{1}, std::vector<int32_t>{-4});
  expect_error(neg.run(), StatusCode::kRuntimeError, {"Gather_6", "-4"});
  OpHarness c(OpType::kGather, "Gather_7");
  c.input(Shape{3, 2}, iota_f(6)).constant(Shape{1}, std::vector<int64_t>{7});
  expect_error(c.infer(), StatusCode::kInvalidModel, {"Gather_7", "constant index 7"});
  OpHarness ax(OpType::kGather, "Gather_8");
  ax.input(Shape{3, 2}, iota_f(6)).input(Shape{1}, std::vector<int64_t>{0});
  ax.node.set_attr_int("axis", 2);
  expect_error(ax.infer(), StatusCode::kInvalidModel, {"Gather_8", "'axis'", "2"});
}

TEST(TensorViews, ReshapeRules) {
  auto reshape = [](const Shape& in, std::vector<int64_t> shape, int64_t allowzero, Shape* out) {
    OpHarness h(OpType::kReshape, "Reshape_1");
    h.input(in, iota_f(in.numel())).constant(Shape{static_cast<int64_t>(shape.size())}, shape);
    if (allowzero) h.node.set_attr_int("allowzero", allowzero);
    Status st = h.run();
    if (st.ok()) {
      *out = h.out_info().shape;
      EXPECT_EQ(h.out<float>(), iota_f(in.numel()));
    }
    return st;
  };
  Shape out;
  ASSERT_TRUE(reshape(Shape{2, 3, 4}, {0, -1}, 0, &out).ok());
  EXPECT_EQ(out, (Shape{2, 12}));
  ASSERT_TRUE(reshape(Shape{2, 3, 4}, {-1}, 0, &out).ok());
  EXPECT_EQ(out, (Shape{24}));
  ASSERT_TRUE(reshape(Shape{2, 3, 4}, {4, 0, 2}, 0, &out).ok());
  EXPECT_EQ(out, (Shape{4, 3, 2}));
  ASSERT_TRUE(reshape(Shape{0, 3}, {3, 0}, 1, &out).ok());
  EXPECT_EQ(out, (Shape{3, 0}));
  expect_error(reshape(Shape{2, 3}, {-1, -1}, 0, &out), StatusCode::kInvalidModel, {"Reshape_1", "more than one -1"});
  expect_error(reshape(Shape{2, 3}, {4, -1}, 0, &out), StatusCode::kInvalidModel, {"Reshape_1", "-1"});
  expect_error(reshape(Shape{2, 3}, {7}, 0, &out), StatusCode::kInvalidModel, {"Reshape_1", "2x3", "7"});
  expect_error(reshape(Shape{2, 3}, {0, -1}, 1, &out), StatusCode::kInvalidModel, {"Reshape_1", "allowzero"});
}

TEST(TensorViews, ViewsAreNoOpsWhenAliasedAndCopyOtherwise) {
  for (OpType op : {OpType::kReshape, OpType::kFlatten, OpType::kSqueeze, OpType::kUnsqueeze, OpType::kIdentity}) {
    for (bool inplace : {false, true}) {
      OpHarness h(op);
      h.input(Shape{2, 1, 3}, iota_f(6));
      if (op == OpType::kReshape) h.constant(Shape{1}, std::vector<int64_t>{6});
      if (op == OpType::kUnsqueeze) h.constant(Shape{1}, std::vector<int64_t>{0});
      ASSERT_TRUE(h.def().is_view);
      ASSERT_TRUE(h.run(nullptr, inplace).ok()) << op_type_name(op);
      EXPECT_EQ(h.out<float>(), iota_f(6));
    }
  }
}

TEST(TensorViews, FlattenSqueezeUnsqueezeShapes) {
  OpHarness f(OpType::kFlatten);
  f.input(Shape{2, 3, 4}, iota_f(24));
  f.node.set_attr_int("axis", -1);
  ASSERT_TRUE(f.infer().ok());
  EXPECT_EQ(f.out_info().shape, (Shape{6, 4}));
  OpHarness f0(OpType::kFlatten);
  f0.input(Shape{2, 3}, iota_f(6));
  f0.node.set_attr_int("axis", 0);
  ASSERT_TRUE(f0.infer().ok());
  EXPECT_EQ(f0.out_info().shape, (Shape{1, 6}));

  OpHarness s_all(OpType::kSqueeze);
  s_all.input(Shape{1, 3, 1, 2}, iota_f(6));
  ASSERT_TRUE(s_all.infer().ok());
  EXPECT_EQ(s_all.out_info().shape, (Shape{3, 2}));
  OpHarness s11(OpType::kSqueeze);
  s11.input(Shape{1, 3, 1, 2}, iota_f(6));
  s11.node.set_attr_ints("axes", {-2});
  ASSERT_TRUE(s11.infer().ok());
  EXPECT_EQ(s11.out_info().shape, (Shape{1, 3, 2}));
  OpHarness sbad(OpType::kSqueeze, "Squeeze_2");
  sbad.input(Shape{1, 3}, iota_f(3)).constant(Shape{1}, std::vector<int64_t>{1});
  expect_error(sbad.infer(), StatusCode::kInvalidModel, {"Squeeze_2", "axis 1", "3"});

  OpHarness u13(OpType::kUnsqueeze);
  u13.input(Shape{3, 2}, iota_f(6)).constant(Shape{2}, std::vector<int64_t>{0, -1});
  ASSERT_TRUE(u13.infer().ok());
  EXPECT_EQ(u13.out_info().shape, (Shape{1, 3, 2, 1}));
  OpHarness u11(OpType::kUnsqueeze);
  u11.input(Shape{3}, iota_f(3));
  u11.node.set_attr_ints("axes", {1});
  ASSERT_TRUE(u11.infer().ok());
  EXPECT_EQ(u11.out_info().shape, (Shape{3, 1}));
  OpHarness udup(OpType::kUnsqueeze, "Unsqueeze_3");
  udup.input(Shape{3}, iota_f(3));
  udup.node.set_attr_ints("axes", {0, -3});
  expect_error(udup.infer(), StatusCode::kInvalidModel, {"Unsqueeze_3", "twice"});
}

TEST(TensorConcat, AxisNegativeAndMismatch) {
  OpHarness h(OpType::kConcat);
  h.input(Shape{2, 1}, std::vector<float>{0, 1}).input(Shape{2, 2}, std::vector<float>{2, 3, 4, 5}).input(Shape{2, 0}, std::vector<float>{});
  h.node.set_attr_int("axis", -1);
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out_info().shape, (Shape{2, 3}));
  EXPECT_EQ(h.out<float>(), (std::vector<float>{0, 2, 3, 1, 4, 5}));
  OpHarness bad(OpType::kConcat, "Concat_4");
  bad.input(Shape{2, 1}, std::vector<float>{0, 1}).input(Shape{3, 1}, std::vector<float>{0, 1, 2});
  bad.node.set_attr_int("axis", 1);
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Concat_4", "3x1"});
  OpHarness ax(OpType::kConcat, "Concat_5");
  ax.input(Shape{2}, std::vector<float>{0, 1});
  ax.node.set_attr_int("axis", 1);
  expect_error(ax.infer(), StatusCode::kInvalidModel, {"Concat_5", "'axis' = 1"});
}

// numpy.pad reference for one axis index.
int64_t naive_pad_src(int64_t o, int64_t b, int64_t n, const std::string& mode) {
  int64_t i = o - b;
  if (i >= 0 && i < n) return i;
  if (mode == "constant") return -1;
  if (mode == "edge") return i < 0 ? 0 : n - 1;
  while (i < 0 || i >= n) {  // reflect, one bounce at a time
    if (i < 0) i = -i;
    if (i >= n) i = 2 * (n - 1) - i;
    if (n == 1) i = 0;
  }
  return i;
}

TEST(TensorPad, ModesMatchNaive) {
  std::mt19937 rng(9);
  for (const std::string mode : {"constant", "reflect", "edge"}) {
    for (int iter = 0; iter < 40; ++iter) {
      const Shape in{1 + static_cast<int64_t>(rng() % 4), 1 + static_cast<int64_t>(rng() % 4), 1 + static_cast<int64_t>(rng() % 5)};
      std::vector<int64_t> pads(6);
      for (int d = 0; d < 3; ++d) {
        for (int side = 0; side < 2; ++side) {
          int64_t p = static_cast<int64_t>(rng() % 6);
          if (rng() % 5 == 0) p = -std::min<int64_t>(static_cast<int64_t>(rng() % 2), in[d] - 1);  // crop
          pads[static_cast<size_t>(d + 3 * side)] = p;
        }
      }
      OpHarness h(OpType::kPad);
      h.input(in, iota_f(in.numel())).constant(Shape{6}, pads).constant(Shape{}, std::vector<float>{-1.f});
      h.node.set_attr_string("mode", mode);
      ASSERT_TRUE(h.run().ok()) << mode;
      const Shape out = h.out_info().shape;
      const auto got = h.out<float>();
      for (int64_t i = 0; i < out.numel(); ++i) {
        const auto oi = unravel(i, out);
        int64_t src = 0;
        bool outside = false;
        for (int d = 0; d < 3; ++d) {
          const int64_t s = naive_pad_src(oi[static_cast<size_t>(d)], pads[static_cast<size_t>(d)], in[d], mode);
          if (s < 0) outside = true;
          src = src * in[d] + s;
        }
        ASSERT_EQ(got[static_cast<size_t>(i)], outside ? -1.f : static_cast<float>(src)) << mode << " iter " << iter;
      }
    }
  }
}

TEST(TensorPad, TwoDimDefaultsAndErrors) {
  OpHarness h(OpType::kPad);
  h.input(Shape{1, 2}, std::vector<int64_t>{5, 6}).constant(Shape{4}, std::vector<int64_t>{0, 1, 1, 0});
  ASSERT_TRUE(h.run().ok());
  EXPECT_EQ(h.out<int64_t>(), (std::vector<int64_t>{0, 5, 6, 0, 0, 0}));
  OpHarness rt(OpType::kPad);  // runtime constant_value
  rt.input(Shape{2}, std::vector<float>{1, 2}).constant(Shape{2}, std::vector<int64_t>{1, 1}).input(Shape{}, std::vector<float>{9});
  ASSERT_TRUE(rt.run().ok());
  EXPECT_EQ(rt.out<float>(), (std::vector<float>{9, 1, 2, 9}));
  OpHarness mode(OpType::kPad, "Pad_1");
  mode.input(Shape{2}, std::vector<float>{1, 2}).constant(Shape{2}, std::vector<int64_t>{1, 1});
  mode.node.set_attr_string("mode", "wrap");
  expect_error(mode.infer(), StatusCode::kUnsupported, {"Pad_1", "'mode'", "wrap"});
  OpHarness len(OpType::kPad, "Pad_2");
  len.input(Shape{2}, std::vector<float>{1, 2}).constant(Shape{3}, std::vector<int64_t>{1, 1, 1});
  expect_error(len.infer(), StatusCode::kInvalidModel, {"Pad_2", "'pads'", "3"});
}

TEST(TensorSplit, Variants) {
  auto check = [](OpHarness& h, std::vector<std::vector<float>> want) {
    ASSERT_TRUE(h.run().ok());
    for (size_t i = 0; i < want.size(); ++i) EXPECT_EQ(h.out<float>(i), want[i]) << "output " << i;
  };
  OpHarness eq(OpType::kSplit);
  eq.input(Shape{2, 4}, iota_f(8)).outputs(2);
  eq.node.set_attr_int("axis", 1);
  check(eq, {{0, 1, 4, 5}, {2, 3, 6, 7}});
  OpHarness attr(OpType::kSplit);  // opset 11
  attr.input(Shape{5}, iota_f(5)).outputs(2);
  attr.node.set_attr_ints("split", {2, 3});
  check(attr, {{0, 1}, {2, 3, 4}});
  OpHarness in13(OpType::kSplit);  // opset 13
  in13.input(Shape{3, 2}, iota_f(6)).constant(Shape{3}, std::vector<int64_t>{1, 0, 2}).outputs(3);
  in13.node.set_attr_int("axis", -2);
  check(in13, {{0, 1}, {}, {2, 3, 4, 5}});
  OpHarness n18(OpType::kSplit);  // opset 18: uneven last chunk
  n18.input(Shape{5}, iota_f(5)).outputs(3);
  n18.node.set_attr_int("num_outputs", 3);
  check(n18, {{0, 1}, {2, 3}, {4}});
  OpHarness bad(OpType::kSplit, "Split_6");
  bad.input(Shape{5}, iota_f(5)).outputs(2);
  bad.node.set_attr_ints("split", {2, 2});
  expect_error(bad.infer(), StatusCode::kInvalidModel, {"Split_6", "sum to 4"});
  OpHarness uneven(OpType::kSplit, "Split_7");
  uneven.input(Shape{5}, iota_f(5)).outputs(2);
  expect_error(uneven.infer(), StatusCode::kInvalidModel, {"Split_7", "equally"});
}

TEST(TensorOps, UnknownAttributeAndWrongTypeNamed) {
  OpHarness h(OpType::kTranspose, "Transpose_1");
  h.input(Shape{2}, iota_f(2));
  h.node.set_attr_int("perm", 0);
  expect_error(h.infer(), StatusCode::kInvalidModel, {"Transpose_1", "'perm'", "ints"});
  OpHarness u(OpType::kGather, "Gather_1");
  u.input(Shape{2}, iota_f(2)).input(Shape{1}, std::vector<int64_t>{0});
  u.node.set_attr_int("batch_dims", 1);
  expect_error(u.infer(), StatusCode::kUnsupported, {"Gather_1", "'batch_dims'"});
  OpHarness arity(OpType::kAdd, "Add_1");
  arity.input(Shape{2}, iota_f(2));
  expect_error(arity.infer(), StatusCode::kInvalidModel, {"Add_1", "inputs"});
}

}  // namespace
}  // namespace synet::testing
