// The Attention op: shape inference and its errors, MACs, the reference
// kernel against a double-precision evaluation, and the kernel create()
// picks for every kernel set this CPU runs against the scalar one.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "compute_test_util.h"
#include "ops/op_def.h"
#include "ref/attention_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

using testing::expect_error;
using testing::OpTest;

OpTest attention(const Shape& q, const Shape& k, const Shape& v) {
  OpTest t(OpType::kAttention, "attn");
  t.input(q, testing::random_floats(static_cast<size_t>(q.numel()), 1))
      .input(k, testing::random_floats(static_cast<size_t>(k.numel()), 2))
      .input(v, testing::random_floats(static_cast<size_t>(v.numel()), 3));
  return t;
}

TEST(ComputeAttention, InfersShapeAndMacs) {
  OpTest t = attention({2, 3, 5, 8}, {2, 3, 7, 8}, {2, 3, 7, 4});
  t.node().set_attr_float("scale", 0.5f);
  ASSERT_TRUE(t.infer().ok()) << t.infer().to_string();
  EXPECT_EQ(t.out_info().shape, (Shape{2, 3, 5, 4}));
  EXPECT_EQ(t.out_info().dtype, DType::kFloat32);
  EXPECT_EQ(t.macs(), uint64_t{2 * 3 * 5 * 7 * (8 + 4)});

  OpTest kt = attention({6, 5, 8}, {6, 8, 7}, {6, 7, 4});
  kt.node().set_attr_float("scale", 1.f);
  kt.node().set_attr_int("k_transposed", 1);
  ASSERT_TRUE(kt.infer().ok()) << kt.infer().to_string();
  EXPECT_EQ(kt.out_info().shape, (Shape{6, 5, 4}));

  OpTest two_d = attention({5, 8}, {7, 8}, {7, 3});  // no batch dims
  two_d.node().set_attr_float("scale", 1.f);
  ASSERT_TRUE(two_d.infer().ok());
  EXPECT_EQ(two_d.out_info().shape, (Shape{5, 3}));
}

TEST(ComputeAttention, RejectsBadNodesWithClearErrors) {
  auto with_scale = [](OpTest t, float s = 1.f) {
    t.node().set_attr_float("scale", s);
    return t;
  };
  expect_error(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}).infer(), {"attn", "'scale'", "missing"});
  expect_error(with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}), std::numeric_limits<float>::infinity()).infer(),
               {"'scale'", "finite"});
  expect_error(with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}), std::nanf("")).infer(), {"'scale'", "finite"});
  {
    OpTest t = with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}));
    t.node().set_attr_int("k_transposed", 2);
    expect_error(t.infer(), {"'k_transposed' = 2", "0 or 1"});
  }
  {
    OpTest t = with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}));
    t.node().set_attr_int("is_causal", 1);  // ONNX-23 Attention's; not ours
    expect_error(t.infer(), {"is_causal"});
  }
  {
    OpTest t = with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4}));
    t.node().set_attr_string("scale", "big");
    expect_error(t.infer(), {"scale"});
  }
  expect_error(with_scale(attention({8}, {7, 8}, {7, 4})).infer(), {"rank >= 2", "8"});
  expect_error(with_scale(attention({2, 5, 8}, {7, 8}, {2, 7, 4})).infer(), {"same rank", "2x5x8", "7x8"});
  expect_error(with_scale(attention({2, 5, 8}, {3, 7, 8}, {2, 7, 4})).infer(),
               {"leading dims", "no broadcasting", "axis 0"});
  expect_error(with_scale(attention({2, 5, 8}, {2, 7, 9}, {2, 7, 4})).infer(), {"D = 9", "D = 8"});
  expect_error(with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 6, 4})).infer(), {"V 2x6x4", "S_k = 7"});
  expect_error(with_scale(attention({2, 5, 8}, {2, 0, 8}, {2, 0, 4})).infer(), {"at least one key"});
  {
    OpTest t = with_scale(attention({2, 5, 8}, {2, 7, 8}, {2, 8, 4}));
    t.node().set_attr_int("k_transposed", 1);  // K read as [D=7?]: its D is 7, not 8
    expect_error(t.infer(), {"k_transposed = 1", "D = 7"});
  }
  {
    OpTest t(OpType::kAttention, "attn");
    t.input({2, 5, 8}, std::vector<float>(80)).input({2, 7, 8}, std::vector<float>(112));
    t.node().set_attr_float("scale", 1.f);
    expect_error(t.infer(), {"attn"});  // two inputs
  }
  {
    OpTest t(OpType::kAttention, "attn");
    t.input({2, 5, 8}, std::vector<float>(80))
        .input_meta(DType::kInt64, {2, 7, 8})
        .input({2, 7, 4}, std::vector<float>(56));
    t.node().set_attr_float("scale", 1.f);
    expect_error(t.infer(), {"K", "int64", "float32"});
  }
}

std::vector<double> naive_attention(const std::vector<float>& q, const std::vector<float>& k,
                                    const std::vector<float>& v, int64_t b, int64_t sq, int64_t sk, int64_t d,
                                    int64_t dv, double scale) {
  std::vector<double> y;
  for (int64_t h = 0; h < b; ++h)
    for (int64_t i = 0; i < sq; ++i) {
      std::vector<double> s(static_cast<size_t>(sk));
      double mx = -1e300, sum = 0;
      for (int64_t j = 0; j < sk; ++j) {
        double acc = 0;
        for (int64_t c = 0; c < d; ++c)
          acc += static_cast<double>(q[static_cast<size_t>((h * sq + i) * d + c)]) *
                 k[static_cast<size_t>((h * sk + j) * d + c)];
        s[static_cast<size_t>(j)] = acc * scale;
        mx = std::max(mx, s[static_cast<size_t>(j)]);
      }
      for (double& x : s) sum += (x = std::exp(x - mx));
      for (int64_t c = 0; c < dv; ++c) {
        double acc = 0;
        for (int64_t j = 0; j < sk; ++j)
          acc += s[static_cast<size_t>(j)] * v[static_cast<size_t>((h * sk + j) * dv + c)];
        y.push_back(acc / sum);
      }
    }
  return y;
}

TEST(ComputeAttention, ReferenceKernelMatchesDoublePrecision) {
  const int64_t b = 3, sq = 9, sk = 13, d = 8, dv = 5;
  const auto q = testing::random_floats(static_cast<size_t>(b * sq * d), 11);
  const auto k = testing::random_floats(static_cast<size_t>(b * sk * d), 12);
  const auto v = testing::random_floats(static_cast<size_t>(b * sk * dv), 13);
  const auto want = naive_attention(q, k, v, b, sq, sk, d, dv, 0.35);
  std::vector<float> y1;
  for (int threads : {1, 3}) {
    OpTest t(OpType::kAttention, "attn");
    t.input({b, sq, d}, q).input({b, sk, d}, k).input({b, sk, dv}, v);
    t.node().set_attr_float("scale", 0.35f);
    ASSERT_TRUE(t.run(threads).ok());
    EXPECT_EQ(t.kernel_name(), "attention_f32_ref");
    testing::expect_near_all(t.out(), want, 1e-5, 1e-6);
    if (threads == 1) y1 = t.out();
    else testing::expect_bit_identical(y1, t.out());
  }
  // The same through the pre-transposed K layout.
  std::vector<float> kt(k.size());
  for (int64_t h = 0; h < b; ++h)
    for (int64_t j = 0; j < sk; ++j)
      for (int64_t c = 0; c < d; ++c)
        kt[static_cast<size_t>((h * d + c) * sk + j)] = k[static_cast<size_t>((h * sk + j) * d + c)];
  OpTest t(OpType::kAttention, "attn");
  t.input({b, sq, d}, q).input({b, d, sk}, kt).input({b, sk, dv}, v);
  t.node().set_attr_float("scale", 0.35f);
  t.node().set_attr_int("k_transposed", 1);
  ASSERT_TRUE(t.run(2).ok());
  testing::expect_near_all(t.out(), want, 1e-5, 1e-6);
}

// create() with an optimized kernel set, run the way the executor does.
std::vector<float> run_with_isa(IsaLevel isa, const Shape& qs, const Shape& ks, const Shape& vs,
                                const std::vector<float>& q, const std::vector<float>& k, const std::vector<float>& v,
                                float scale, bool k_transposed, std::string* kernel_name,
                                const AttentionQ8Quant* int8_scores = nullptr, bool token_major = false) {
  Node node;
  node.name = "attn";
  node.op = OpType::kAttention;
  node.set_attr_float("scale", scale);
  if (k_transposed) node.set_attr_int("k_transposed", 1);
  if (token_major) node.set_attr_int("token_major", 1);
  if (int8_scores != nullptr) {
    node.set_attr_float("q_scale", int8_scores->q_scale);
    node.set_attr_int("q_zero_point", int8_scores->q_zero_point);
    node.set_attr_float("k_scale", int8_scores->k_scale);
  }
  node.inputs = {0, 1, 2};
  node.outputs = {3};
  TensorInfo ti[3], out;
  const Shape shapes[3] = {qs, ks, vs};
  const TensorInfo* ins[3];
  for (int i = 0; i < 3; ++i) {
    ti[i].name = "in" + std::to_string(i);
    ti[i].dtype = DType::kFloat32;
    ti[i].shape = shapes[i];
    ti[i].kind = TensorKind::kInput;
    ins[i] = &ti[i];
  }
  TensorInfo* outs[] = {&out};
  const NodeView view{node, ins, outs};
  const OpDef* def = find_op_def(OpType::kAttention);
  EXPECT_TRUE(def->infer(view).ok());
  KernelConfig cfg;
  cfg.isa = isa;
  cfg.num_threads = 2;
  cfg.cpu = &cpu_features();
  auto kernel = def->create(view, cfg);
  EXPECT_TRUE(kernel.ok());
  if (!kernel.ok()) return {};
  *kernel_name = (*kernel)->name();
  std::vector<float> y(static_cast<size_t>(out.shape.numel()), std::nanf(""));
  std::vector<std::byte> scratch((*kernel)->scratch_bytes() + 64);
  void* aligned = scratch.data() + (64 - reinterpret_cast<uintptr_t>(scratch.data()) % 64) % 64;
  const TensorRef in_refs[3] = {{DType::kFloat32, qs, const_cast<float*>(q.data())},
                                {DType::kFloat32, ks, const_cast<float*>(k.data())},
                                {DType::kFloat32, vs, const_cast<float*>(v.data())}};
  const TensorRef out_ref{DType::kFloat32, out.shape, y.data()};
  ThreadPool pool(2);
  KernelArgs args;
  args.inputs = in_refs;
  args.outputs = std::span<const TensorRef>(&out_ref, 1);
  args.scratch = aligned;
  args.pool = &pool;
  EXPECT_TRUE((*kernel)->run(args).ok());
  return y;
}

TEST(ComputeAttention, OptimizedKernelSetsMatchScalar) {
  const Shape qs{2, 3, 37, 24}, ks{2, 3, 150, 24}, vs{2, 3, 150, 20};
  const auto q = testing::random_floats(static_cast<size_t>(qs.numel()), 21);
  const auto k = testing::random_floats(static_cast<size_t>(ks.numel()), 22);
  const auto v = testing::random_floats(static_cast<size_t>(vs.numel()), 23);
  std::string name;
  const auto want = run_with_isa(IsaLevel::kScalar, qs, ks, vs, q, k, v, 0.2f, false, &name);
  EXPECT_EQ(name, "attention_f32_ref");
  std::vector<double> want_d(want.begin(), want.end());
  int tested = 0;
  for (IsaLevel isa : {IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon}) {
    if (!isa_supported(isa, cpu_features())) continue;
    SCOPED_TRACE(isa_name(isa));
    const auto got = run_with_isa(isa, qs, ks, vs, q, k, v, 0.2f, false, &name);
    EXPECT_NE(name.find("flash"), std::string::npos) << name;
    EXPECT_NE(name.find(isa_name(isa)), std::string::npos) << name;
    testing::expect_near_all(got, want_d, 1e-5, 1e-5);
    ++tested;
  }
  if (tested == 0) GTEST_SKIP() << "no optimized kernel set on this CPU";
}

// [n][a][b][w] -> [n][b][a][w]: head-major [n][H][S][W] <-> token-major [n][S][H][W].
std::vector<float> swap_middle(const std::vector<float>& x, int64_t n, int64_t a, int64_t b, int64_t w) {
  std::vector<float> y(x.size());
  for (int64_t i = 0; i < n; ++i)
    for (int64_t j = 0; j < a; ++j)
      for (int64_t l = 0; l < b; ++l)
        for (int64_t c = 0; c < w; ++c)
          y[static_cast<size_t>(((i * b + l) * a + j) * w + c)] = x[static_cast<size_t>(((i * a + j) * b + l) * w + c)];
  return y;
}

TEST(ComputeAttention, TokenMajorShapesAndErrors) {
  auto tm = [](const Shape& q, const Shape& k, const Shape& v, bool kt = false, int64_t flag = 1) {
    OpTest t = attention(q, k, v);
    t.node().set_attr_float("scale", 1.f);
    t.node().set_attr_int("token_major", flag);
    if (kt) t.node().set_attr_int("k_transposed", 1);
    return t;
  };
  OpTest ok = tm({2, 5, 3, 8}, {2, 7, 3, 8}, {2, 7, 3, 4});
  ASSERT_TRUE(ok.infer().ok()) << ok.infer().to_string();
  EXPECT_EQ(ok.out_info().shape, (Shape{2, 5, 3, 4}));
  EXPECT_EQ(ok.macs(), uint64_t{2 * 3 * 5 * 7 * (8 + 4)});
  expect_error(tm({2, 5, 3, 8}, {2, 7, 3, 8}, {2, 7, 3, 4}, false, 2).infer(), {"'token_major' = 2", "0 or 1"});
  expect_error(tm({2, 5, 3, 8}, {2, 8, 3, 7}, {2, 7, 3, 4}, true).infer(),
               {"token_major = 1", "k_transposed must be 0"});
  expect_error(tm({5, 8}, {7, 8}, {7, 4}).infer(), {"rank >= 3", "[..., S_q, H, D]"});
  expect_error(tm({2, 5, 3, 8}, {2, 7, 4, 8}, {2, 7, 3, 4}).infer(), {"same head count H", "axis 2"});
  expect_error(tm({2, 5, 3, 8}, {2, 7, 3, 6}, {2, 7, 3, 4}).infer(), {"D = 6"});
}

// The same problem head-major and token-major, through create() and run()
// on every kernel set (FP32 and INT8 scores): the outputs are the same
// values, laid out token-major.
TEST(ComputeAttention, TokenMajorRunsAsTheHeadMajorTransposed) {
  const int64_t n = 2, h = 3, sq = 29, sk = 70, d = 24, dv = 20;
  const Shape qs{n, h, sq, d}, ks{n, h, sk, d}, vs{n, h, sk, dv};
  const auto q = testing::random_floats(static_cast<size_t>(qs.numel()), 41);
  const auto k = testing::random_floats(static_cast<size_t>(ks.numel()), 42);
  const auto v = testing::random_floats(static_cast<size_t>(vs.numel()), 43);
  const auto q_tm = swap_middle(q, n, h, sq, d), k_tm = swap_middle(k, n, h, sk, d);
  const auto v_tm = swap_middle(v, n, h, sk, dv);
  AttentionQ8Quant qq;
  qq.q_scale = 2.f / 255.f;
  qq.q_zero_point = 128;
  qq.k_scale = 1.f / 127.f;
  std::string name;
  for (IsaLevel isa : {IsaLevel::kScalar, IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon}) {
    if (!isa_supported(isa, cpu_features())) continue;
    const AttentionQ8Quant* const variants[] = {nullptr, &qq};
    for (const AttentionQ8Quant* scores : variants) {
      SCOPED_TRACE(std::string(isa_name(isa)) + (scores != nullptr ? " int8 scores" : " fp32"));
      const auto want = run_with_isa(isa, qs, ks, vs, q, k, v, 0.2f, false, &name, scores);
      const auto got = run_with_isa(isa, {n, sq, h, d}, {n, sk, h, d}, {n, sk, h, dv}, q_tm, k_tm, v_tm, 0.2f, false,
                                    &name, scores, true);
      EXPECT_EQ(swap_middle(want, n, h, sq, dv), got) << name;
    }
  }
}

TEST(ComputeAttention, Int8ScoreAttributesComeTogetherAndAreChecked) {
  auto with = [](std::initializer_list<std::pair<const char*, double>> attrs) {
    OpTest t = attention({2, 5, 8}, {2, 7, 8}, {2, 7, 4});
    t.node().set_attr_float("scale", 1.f);
    for (const auto& [name, value] : attrs) {
      if (std::string(name) == "q_zero_point") t.node().set_attr_int(name, static_cast<int64_t>(value));
      else t.node().set_attr_float(name, static_cast<float>(value));
    }
    return t.infer();
  };
  EXPECT_TRUE(with({{"q_scale", 0.01}, {"q_zero_point", 3}, {"k_scale", 0.02}}).ok());
  expect_error(with({{"q_scale", 0.01}, {"k_scale", 0.02}}), {"attn", "q_zero_point", "2 of them"});
  expect_error(with({{"q_scale", 0.01}, {"q_zero_point", 256}, {"k_scale", 0.02}}), {"q_zero_point = 256", "uint8"});
  expect_error(with({{"q_scale", 0.0}, {"q_zero_point", 3}, {"k_scale", 0.02}}), {"q_scale = 0", "> 0"});
  expect_error(with({{"q_scale", 0.01}, {"q_zero_point", 3}, {"k_scale", std::nan("")}}), {"k_scale = nan", "finite"});
}

// With INT8 scores every set runs the INT8 kernels (the scalar one the
// reference) and they agree with each other as the FP32 sets do; the result
// is not the FP32 one (the quantization is really applied).
TEST(ComputeAttention, Int8ScoresRunOnEveryKernelSet) {
  const Shape qs{2, 3, 53, 24}, ks{2, 3, 150, 24}, vs{2, 3, 150, 20};
  const auto q = testing::random_floats(static_cast<size_t>(qs.numel()), 31);
  const auto k = testing::random_floats(static_cast<size_t>(ks.numel()), 32);
  const auto v = testing::random_floats(static_cast<size_t>(vs.numel()), 33);
  AttentionQ8Quant qq;
  qq.q_scale = 2.f / 255.f;  // random_floats lie in [-1, 1]
  qq.q_zero_point = 128;
  qq.k_scale = 1.f / 127.f;
  std::string name;
  const auto want = run_with_isa(IsaLevel::kScalar, qs, ks, vs, q, k, v, 2.f, false, &name, &qq);
  EXPECT_EQ(name, "attention_q8_ref");
  const auto fp32 = run_with_isa(IsaLevel::kScalar, qs, ks, vs, q, k, v, 2.f, false, &name);
  double moved = 0;
  for (size_t i = 0; i < want.size(); ++i) moved = std::max(moved, std::fabs(static_cast<double>(want[i]) - fp32[i]));
  EXPECT_GT(moved, 1e-4);
  const std::vector<double> want_d(want.begin(), want.end());
  int tested = 0;
  for (IsaLevel isa : {IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon}) {
    if (!isa_supported(isa, cpu_features())) continue;
    SCOPED_TRACE(isa_name(isa));
    const auto got = run_with_isa(isa, qs, ks, vs, q, k, v, 2.f, false, &name, &qq);
    EXPECT_EQ(name.rfind("attn_q8_", 0), 0u) << name;
    EXPECT_NE(name.find(isa_name(isa)), std::string::npos) << name;
    testing::expect_near_all(got, want_d, 1e-5, 1e-5);
    ++tested;
  }
  if (tested == 0) GTEST_SKIP() << "no optimized kernel set on this CPU";
}

}  // namespace
}  // namespace synet
