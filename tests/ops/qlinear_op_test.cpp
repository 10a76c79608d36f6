// The QLinear op (ops/compute/qlinear_op.cpp) through its own attribute
// parsing, at every kernel set this CPU runs (kScalar = the portable
// micro-kernel), 1 and 2 threads:
//   - bit-exact against the triple loop qlinear_ref (kernels/ref/qgemm_ref.h),
//     so every optimized path equals the scalar path;
//   - dequantised, within half a quantization step (+ float noise) of the
//     same linear layer in FP32 (uint8 output), or within float rounding of it
//     (float output);
//   - odd K / features / tokens, tails of every tile, split K, rank-3 input;
//   - the errors of a malformed node.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "ops/op_def.h"
#include "platform/cpu_features.h"
#include "ref/qgemm_ref.h"
#include "tensor_test_util.h"
#include "thread_pool.h"

namespace synet {
namespace {

using testing::expect_error;
using testing::OpHarness;

enum class Form { kU8, kU8Relu, kU8Residual, kF32, kF32Relu };

struct Case {
  Shape x;  // [.., K]
  int64_t f;
  Form form;
  bool bias;
};

struct Data {
  std::vector<uint8_t> x, r;
  std::vector<int8_t> w;
  std::vector<float> scale, bias;
  int32_t x_zp = 0, y_zp = 0, r_zp = 0;
  float r_scale = 0.f;
};

bool u8_out(Form f) { return f == Form::kU8 || f == Form::kU8Relu || f == Form::kU8Residual; }

void set_attrs(Node& node, const Case& c, const Data& d) {
  node.set_attr_int("x_zero_point", d.x_zp);
  if (u8_out(c.form)) {
    node.set_attr_int("y_zero_point", d.y_zp);
    if (c.form == Form::kU8Relu) node.set_attr_int("y_min", d.y_zp);
    if (c.form == Form::kU8Residual) {
      node.set_attr_int("residual_zero_point", d.r_zp);
      node.set_attr_float("residual_scale", d.r_scale);
    }
  } else {
    node.set_attr_string("output", "float32");
    if (c.form == Form::kF32Relu) node.set_attr_int("relu", 1);
  }
}

// create() with kernel set `isa`, run the way the executor does (64-byte
// aligned arena scratch, a thread pool); the output's raw bytes.
std::vector<std::byte> run_op(IsaLevel isa, int threads, const Case& c, const Data& d, std::string* kernel_name) {
  const int64_t k = c.x[c.x.rank - 1];
  Shape ys = c.x;
  ys[ys.rank - 1] = c.f;
  Node node;
  node.name = "qlin";
  node.op = OpType::kQLinear;
  set_attrs(node, c, d);
  TensorInfo ti[5], out;
  auto make = [&](int i, DType dt, const Shape& s, const void* data, bool constant) {
    ti[i].name = "in" + std::to_string(i);
    ti[i].dtype = dt;
    ti[i].shape = s;
    ti[i].kind = constant ? TensorKind::kConstant : TensorKind::kInput;
    ti[i].data = constant ? static_cast<const std::byte*>(data) : nullptr;
  };
  make(0, DType::kUint8, c.x, d.x.data(), false);
  make(1, DType::kInt8, Shape{c.f, k}, d.w.data(), true);
  make(2, DType::kFloat32, Shape{c.f}, d.scale.data(), true);
  make(3, DType::kFloat32, Shape{c.f}, d.bias.data(), true);
  make(4, DType::kUint8, ys, d.r.data(), false);
  const bool res = c.form == Form::kU8Residual;
  const TensorInfo* ins[5] = {&ti[0], &ti[1], &ti[2], c.bias ? &ti[3] : nullptr, &ti[4]};
  TensorInfo* outs[] = {&out};
  const size_t n_in = res ? 5 : 4;
  node.inputs = {0, 1, 2, c.bias ? 3 : -1};
  if (res) node.inputs.push_back(4);
  node.outputs = {5};
  const NodeView view{node, std::span<const TensorInfo* const>(ins, n_in), outs};
  const OpDef* def = find_op_def(OpType::kQLinear);
  EXPECT_NE(def, nullptr);
  const Status inf = def->infer(view);
  EXPECT_TRUE(inf.ok()) << inf.to_string();
  if (!inf.ok()) return {};
  EXPECT_EQ(out.shape, ys);
  EXPECT_EQ(out.dtype, u8_out(c.form) ? DType::kUint8 : DType::kFloat32);
  KernelConfig cfg;
  cfg.isa = isa;
  cfg.num_threads = threads;
  cfg.cpu = &cpu_features();
  auto kernel = def->create(view, cfg);
  EXPECT_TRUE(kernel.ok()) << kernel.status().to_string();
  if (!kernel.ok()) return {};
  *kernel_name = (*kernel)->name();
  // 0xCD: an element the kernel forgets to write shows up as a mismatch.
  std::vector<std::byte> y(out.nbytes(), std::byte{0xCD});
  std::vector<std::byte> scratch((*kernel)->scratch_bytes() + 64);
  void* aligned = scratch.data() + (64 - reinterpret_cast<uintptr_t>(scratch.data()) % 64) % 64;
  const TensorRef in_refs[5] = {{DType::kUint8, c.x, const_cast<uint8_t*>(d.x.data())},
                                {DType::kInt8, ti[1].shape, const_cast<int8_t*>(d.w.data())},
                                {DType::kFloat32, ti[2].shape, const_cast<float*>(d.scale.data())},
                                {DType::kFloat32, ti[3].shape, c.bias ? const_cast<float*>(d.bias.data()) : nullptr},
                                {DType::kUint8, ys, const_cast<uint8_t*>(d.r.data())}};
  const TensorRef out_ref{out.dtype, ys, y.data()};
  ThreadPool pool(threads);
  KernelArgs args;
  args.inputs = std::span<const TensorRef>(in_refs, n_in);
  args.outputs = std::span<const TensorRef>(&out_ref, 1);
  args.scratch = aligned;
  args.pool = threads > 1 ? &pool : nullptr;
  const Status st = (*kernel)->run(args);
  EXPECT_TRUE(st.ok()) << st.to_string();
  return y;
}

Data random_data(const Case& c, std::mt19937& rng) {
  const int64_t k = c.x[c.x.rank - 1], t = c.x.numel() / std::max<int64_t>(k, 1);
  Data d;
  std::uniform_int_distribution<int> u8(0, 255), s8(-127, 127), zp(1, 254);
  std::uniform_real_distribution<float> sc(0.5f, 2.f), bi(-20.f, 20.f);
  d.x.resize(static_cast<size_t>(c.x.numel()));
  d.r.resize(static_cast<size_t>(t * c.f));
  d.w.resize(static_cast<size_t>(c.f * k));
  for (auto& v : d.x) v = static_cast<uint8_t>(u8(rng));
  for (auto& v : d.r) v = static_cast<uint8_t>(u8(rng));
  for (auto& v : d.w) v = static_cast<int8_t>(s8(rng));
  // Scales that keep sum (x - zx) w (|.| up to ~ 128 * 127 * sqrt(K)) inside
  // the uint8 range, so the tests exercise rounding more than saturation.
  const float base = 1.f / (40.f * std::sqrt(static_cast<float>(std::max<int64_t>(k, 1))) * 64.f);
  d.scale.resize(static_cast<size_t>(c.f));
  d.bias.resize(static_cast<size_t>(c.f));
  for (auto& v : d.scale) v = sc(rng) * base;
  for (auto& v : d.bias) v = bi(rng);
  d.x_zp = zp(rng), d.y_zp = zp(rng), d.r_zp = zp(rng);
  d.r_scale = 0.6f;
  return d;
}

std::vector<std::byte> reference(const Case& c, const Data& d) {
  const int64_t k = c.x[c.x.rank - 1], t = c.x.numel() / std::max<int64_t>(k, 1);
  std::vector<std::byte> y(static_cast<size_t>(t * c.f) * (u8_out(c.form) ? 1 : 4));
  QgemmEpilogue ep;
  ep.out = u8_out(c.form) ? QOutType::kU8 : QOutType::kF32;
  ep.c = y.data();
  ep.ldc = c.f;
  ep.scale = d.scale.data();
  ep.bias = c.bias ? d.bias.data() : nullptr;
  ep.out_zp = d.y_zp;
  ep.out_min = c.form == Form::kU8Relu ? d.y_zp : 0;
  ep.relu = c.form == Form::kF32Relu;
  if (c.form == Form::kU8Residual)
    ep.residual = d.r.data(), ep.ld_residual = c.f, ep.res_zp = d.r_zp, ep.res_scale = d.r_scale;
  qlinear_ref(t, c.f, k, d.x.data(), k, d.x_zp, d.w.data(), k, ep);
  return y;
}

// The layer in double on the dequantised values (x_scale 1: the output
// scale is `scale`), the bound of the requantised result.
void expect_tracks_fp32(const Case& c, const Data& d, const std::vector<std::byte>& got) {
  const int64_t k = c.x[c.x.rank - 1], t = c.x.numel() / std::max<int64_t>(k, 1);
  for (int64_t i = 0; i < t; ++i)
    for (int64_t f = 0; f < c.f; ++f) {
      double acc = 0, mag = 0;
      for (int64_t j = 0; j < k; ++j) {
        const double p = double(int(d.x[static_cast<size_t>(i * k + j)]) - d.x_zp) * d.w[static_cast<size_t>(f * k + j)];
        acc += p;
        mag += std::fabs(p);
      }
      const size_t e = static_cast<size_t>(i * c.f + f);
      double v = acc * d.scale[static_cast<size_t>(f)] + (c.bias ? d.bias[static_cast<size_t>(f)] : 0.0);
      if (u8_out(c.form)) {
        if (c.form == Form::kU8Residual) v += (int(d.r[e]) - d.r_zp) * double(d.r_scale);
        v = std::clamp(v + d.y_zp, c.form == Form::kU8Relu ? double(d.y_zp) : 0.0, 255.0);
        const auto q = static_cast<double>(std::to_integer<int>(got[e]));
        ASSERT_NEAR(q, v, 0.5 + 1e-4 * (1 + std::fabs(v))) << "token " << i << " feature " << f;
      } else {
        if (c.form == Form::kF32Relu) v = std::max(v, 0.0);
        float g;
        std::memcpy(&g, got.data() + 4 * e, 4);
        const double tol = 1e-5 * (mag * d.scale[static_cast<size_t>(f)] + 20.0);
        ASSERT_NEAR(g, v, tol) << "token " << i << " feature " << f;
      }
    }
}

std::vector<IsaLevel> isas() {
  std::vector<IsaLevel> out;
  for (IsaLevel i : {IsaLevel::kScalar, IsaLevel::kAvx2, IsaLevel::kAvx512, IsaLevel::kNeon})
    if (i == IsaLevel::kScalar || isa_supported(i, cpu_features())) out.push_back(i);
  return out;
}

TEST(QLinear, EveryKernelSetEqualsTheReferenceAndTracksFp32) {
  std::mt19937 rng(11);
  const Case fixed[] = {
      {Shape{1, 1}, 1, Form::kU8, false},           // the smallest
      {Shape{3, 5}, 7, Form::kU8, true},            // every tail at once
      {Shape{9, 17}, 49, Form::kU8Relu, true},      // features = NR + 1 (avx512vnni: 48)
      {Shape{2, 13, 61}, 33, Form::kU8Residual, true},  // rank 3: tokens = 26
      {Shape{17, 8}, 16, Form::kF32, true},
      {Shape{7, 31}, 97, Form::kF32Relu, false},
      {Shape{3, 2053}, 19, Form::kU8, true},        // K past one K block: split K
      {Shape{197, 96}, 50, Form::kF32, true},       // ViT-like token count
  };
  std::vector<Case> cases(std::begin(fixed), std::end(fixed));
  std::uniform_int_distribution<int> tok(1, 40), kk(1, 130), ff(1, 110), form(0, 4), coin(0, 1);
  for (int i = 0; i < 12; ++i)
    cases.push_back({Shape{tok(rng), kk(rng)}, ff(rng), static_cast<Form>(form(rng)), coin(rng) == 1});
  int variants = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(::testing::Message() << "x " << c.x.to_string() << " features " << c.f << " form "
                                      << static_cast<int>(c.form) << " bias " << c.bias);
    const Data d = random_data(c, rng);
    const std::vector<std::byte> want = reference(c, d);
    for (IsaLevel isa : isas())
      for (int threads : {1, 2}) {
        SCOPED_TRACE(::testing::Message() << isa_name(isa) << ", " << threads << " thread(s)");
        std::string name;
        const std::vector<std::byte> got = run_op(isa, threads, c, d, &name);
        ASSERT_EQ(got.size(), want.size());
        EXPECT_TRUE(got == want) << "kernel " << name << " differs from qlinear_ref";
        if (isa != IsaLevel::kScalar) {
          EXPECT_EQ(name.find("scalar"), std::string::npos) << name;
        }
        ++variants;
      }
    expect_tracks_fp32(c, d, want);
  }
  EXPECT_GE(variants, static_cast<int>(cases.size()) * 2);
}

TEST(QLinear, HandComputedFloatOutput) {
  // X [2, 2] zp 3, W [1, 2] = {2, -1}: acc = 2 (x0 - 3) - (x1 - 3); y = acc * 0.5 + 1.
  OpHarness h(OpType::kQLinear);
  h.node.set_attr_int("x_zero_point", 3);
  h.node.set_attr_string("output", "float32");
  h.input<uint8_t>({2, 2}, {5, 3, 3, 9}).constant<int8_t>({1, 2}, {2, -1}).constant<float>({1}, {0.5f});
  h.constant<float>({1}, {1.f});
  const Status st = h.run();
  ASSERT_TRUE(st.ok()) << st.to_string();
  EXPECT_EQ(h.out_info().dtype, DType::kFloat32);
  EXPECT_EQ(h.out<float>(), (std::vector<float>{3.f, -2.f}));  // (4 * .5 + 1, -6 * .5 + 1)
}

TEST(QLinear, RefusesMalformedNodesWithAReason) {
  {
    OpHarness h(OpType::kQLinear);  // W's K differs from X's
    h.input<uint8_t>({2, 3}, {0, 0, 0, 0, 0, 0}).constant<int8_t>({1, 2}, {1, 1}).constant<float>({1}, {1.f});
    expect_error(h.infer(), StatusCode::kInvalidModel, {"K = 2", "K = 3"});
  }
  {
    OpHarness h(OpType::kQLinear);  // float activations are not QLinear's
    h.input<float>({1, 1}, {0.f}).constant<int8_t>({1, 1}, {1}).constant<float>({1}, {1.f});
    expect_error(h.infer(), StatusCode::kUnsupported, {"uint8"});
  }
  {
    OpHarness h(OpType::kQLinear);  // weights computed at run time
    h.input<uint8_t>({1, 1}, {0}).input<int8_t>({1, 1}, {1}).constant<float>({1}, {1.f});
    expect_error(h.infer(), StatusCode::kUnsupported, {"must be a constant"});
  }
  {
    OpHarness h(OpType::kQLinear);  // scale per feature
    h.input<uint8_t>({1, 1}, {0}).constant<int8_t>({2, 1}, {1, 1}).constant<float>({1}, {1.f});
    expect_error(h.infer(), StatusCode::kInvalidModel, {"expected [2]"});
  }
  {
    OpHarness h(OpType::kQLinear);  // a residual needs a uint8 output
    h.node.set_attr_string("output", "float32");
    h.input<uint8_t>({1, 1}, {0}).constant<int8_t>({1, 1}, {1}).constant<float>({1}, {1.f}).absent();
    h.input<uint8_t>({1, 1}, {0});
    expect_error(h.infer(), StatusCode::kUnsupported, {"residual"});
  }
  {
    OpHarness h(OpType::kQLinear);
    h.node.set_attr_int("x_zero_point", 256);
    h.input<uint8_t>({1, 1}, {0}).constant<int8_t>({1, 1}, {1}).constant<float>({1}, {1.f});
    expect_error(h.infer(), StatusCode::kInvalidModel, {"x_zero_point", "256"});
  }
}

}  // namespace
}  // namespace synet
