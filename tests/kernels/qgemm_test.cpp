// Packed INT8 GEMM (kernels/common/qgemm.*) against qgemm_ref for every
// micro-kernel this CPU runs, the sub-feature fallbacks included (VNNI /
// AVX-VNNI / dotprod off): exact equality of the uint8 (or float) outputs over
// random and prime shapes with tails of every tile size, split and unsplit K,
// zero points 0 / 128 / 255 / random, residual, ReLU clamps, float output,
// extreme values, half-way rounding cases, raw / transposed / callback B, and
// 1 vs 3 threads.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/qgemm.h"
#include "kernel_test_util.h"
#include "qkernel_variants.h"
#include "ref/qgemm_ref.h"
#include "thread_pool.h"

namespace synet {
namespace {

using namespace test;  // NOLINT(google-build-using-namespace)

using Variant = QVariant;
const auto variants = qkernel_variants;

struct Problem {
  int64_t m = 1, n = 1, k = 1;
  std::vector<int8_t> w;
  std::vector<uint8_t> b, res;
  std::vector<float> scale, bias;
  int32_t b_zp = 0;
  QgemmEpilogue ep;
};

enum class Out { kU8, kU8Relu, kU8Residual, kF32, kF32Relu };
const Out kOuts[] = {Out::kU8, Out::kU8Relu, Out::kU8Residual, Out::kF32, Out::kF32Relu};

Problem make(int64_t m, int64_t n, int64_t k, int32_t b_zp, Out out, std::mt19937& rng) {
  Problem p;
  p.m = m;
  p.n = n;
  p.k = k;
  p.b_zp = b_zp;
  std::uniform_int_distribution<int> wd(-127, 127), bd(0, 255);
  p.w.resize(static_cast<size_t>(m * k));
  p.b.resize(static_cast<size_t>(k * n));
  p.res.resize(static_cast<size_t>(m * n));
  for (auto& v : p.w) v = static_cast<int8_t>(wd(rng));
  for (auto& v : p.b) v = static_cast<uint8_t>(bd(rng));
  for (auto& v : p.res) v = static_cast<uint8_t>(bd(rng));
  // Scales that spread the outputs over the u8 range, with some clamping.
  std::uniform_real_distribution<float> sd(0.3f, 3.f), bias_d(-20.f, 20.f);
  const float unit = 50.f / (std::sqrt(static_cast<float>(k)) * 73.f * 74.f);
  for (int64_t i = 0; i < m; ++i) {
    p.scale.push_back(sd(rng) * unit * (i % 7 == 3 ? -1.f : 1.f));
    p.bias.push_back(bias_d(rng));
  }
  p.ep.scale = p.scale.data();
  p.ep.bias = (m % 2 == 0) ? p.bias.data() : nullptr;
  p.ep.out_zp = 1 + static_cast<int32_t>(rng() % 250);
  switch (out) {
    case Out::kU8: break;
    case Out::kU8Relu:
      p.ep.out_min = p.ep.out_zp;
      p.ep.out_max = 250;
      break;
    case Out::kU8Residual:
      p.ep.residual = p.res.data();
      p.ep.ld_residual = n;
      p.ep.res_zp = static_cast<int32_t>(rng() % 256);
      p.ep.res_scale = 0.37f;
      break;
    case Out::kF32: p.ep.out = QOutType::kF32; break;
    case Out::kF32Relu:
      p.ep.out = QOutType::kF32;
      p.ep.relu = true;
      break;
  }
  return p;
}

size_t out_bytes(const Problem& p) {
  return static_cast<size_t>(p.m * p.n) * (p.ep.out == QOutType::kF32 ? sizeof(float) : 1);
}

std::vector<uint8_t> run_ref(const Problem& p) {
  std::vector<uint8_t> c(out_bytes(p), 0xCD);
  QgemmEpilogue ep = p.ep;
  ep.c = c.data();
  ep.ldc = p.n;
  qgemm_ref(p.m, p.n, p.k, p.w.data(), p.k, p.b.data(), p.n, false, p.b_zp, ep);
  return c;
}

enum class BForm { kRaw, kTrans, kCallback };

struct RowsSource {
  const Problem* p;
};

// A pack callback that reads the raw matrix, as a convolution's would gather.
void pack_rows(const void* ctx, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t* dst) {
  const Problem& p = *static_cast<const RowsSource*>(ctx)->p;
  for (int64_t r = 0; r < kc; ++r)
    for (int j = 0; j < nr; ++j)
      dst[r * nr + j] = col0 + j < p.n ? p.b[static_cast<size_t>((k0 + r) * p.n + col0 + j)] : 0x5A;
}

std::vector<uint8_t> run_packed(const Variant& v, const Problem& p, BForm form, int threads, bool real_cpu) {
  // The variant's kernel, blocked for this CPU's caches or the defaults.
  const QgemmPlan pl = qgemm_plan(qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot),
                                  real_cpu ? &cpu_features() : nullptr, p.m, p.n, p.k, threads);
  const QgemmWeights w = qgemm_pack_weights(pl, p.w.data(), p.k, p.b_zp);
  std::vector<uint8_t> bt(p.b.size());
  for (int64_t q = 0; q < p.k; ++q)
    for (int64_t j = 0; j < p.n; ++j) bt[static_cast<size_t>(j * p.k + q)] = p.b[static_cast<size_t>(q * p.n + j)];
  RowsSource src{&p};
  QgemmB b;
  if (form == BForm::kRaw) b = {p.b.data(), p.n, false, nullptr, nullptr};
  if (form == BForm::kTrans) b = {bt.data(), p.k, true, nullptr, nullptr};
  if (form == BForm::kCallback) b = {nullptr, 0, false, pack_rows, &src};
  std::vector<uint8_t> c(out_bytes(p), 0xCD);
  QgemmEpilogue ep = p.ep;
  ep.c = c.data();
  ep.ldc = p.n;
  Scratch scratch(pl.scratch_bytes() + 64);
  auto* s = reinterpret_cast<std::byte*>((reinterpret_cast<uintptr_t>(scratch.get()) + 63) & ~uintptr_t{63});
  ThreadPool pool(threads);
  qgemm_run(pl, w, b, ep, s, &pool);
  return c;
}

void expect_same(const std::vector<uint8_t>& got, const std::vector<uint8_t>& want, const Problem& p,
                 const std::string& what) {
  ASSERT_EQ(got.size(), want.size());
  size_t bad = 0;
  const bool f32 = p.ep.out == QOutType::kF32;
  const size_t elem = f32 ? 4 : 1;
  for (size_t i = 0; i < want.size() / elem; ++i) {
    if (std::memcmp(got.data() + i * elem, want.data() + i * elem, elem) != 0 && bad++ < 3) {
      if (f32) {
        float g, w;
        std::memcpy(&g, got.data() + i * 4, 4);
        std::memcpy(&w, want.data() + i * 4, 4);
        ADD_FAILURE() << what << ": element " << i << " got " << g << " want " << w;
      } else {
        ADD_FAILURE() << what << ": element " << i << " got " << int{got[i]} << " want " << int{want[i]};
      }
    }
  }
  EXPECT_EQ(bad, 0u) << what;
}

std::string describe(const Variant& v, const Problem& p, const char* extra) {
  std::ostringstream set;
  PrintTo(v.isa, &set);
  return set.str() + "/" + v.name + " m=" + std::to_string(p.m) + " n=" + std::to_string(p.n) + " k=" + std::to_string(p.k) +
         " zb=" + std::to_string(p.b_zp) + " " + extra;
}

TEST(QgemmKernels, EveryRunnableKernelIsListed) {
  const auto vs = variants();
  ASSERT_FALSE(vs.empty());
  std::string names;
  for (const auto& v : vs) names += v.name + " ";
  std::printf("[ qgemm kernels ] %s\n", names.c_str());
#if defined(SYNET_HAVE_X86_KERNELS)
  if (cpu_features().has_avx512_vnni && isa_supported(IsaLevel::kAvx512, cpu_features())) {
    EXPECT_NE(names.find("avx512vnni"), std::string::npos);
  }
  if (isa_supported(IsaLevel::kAvx512, cpu_features())) {
    EXPECT_NE(names.find("avx512bw"), std::string::npos);
  }
  if (cpu_features().has_avx_vnni && isa_supported(IsaLevel::kAvx2, cpu_features())) {
    EXPECT_NE(names.find("avxvnni"), std::string::npos);
  }
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
  EXPECT_NE(names.find("__neon "), std::string::npos);
  if (cpu_features().has_neon_dotprod) {
    EXPECT_NE(names.find("neondot"), std::string::npos);
  }
#endif
}

TEST(QgemmKernels, RandomShapesEveryOutputForm) {
  std::mt19937 rng(42);
  std::uniform_int_distribution<int64_t> dim(1, 70), kdim(1, 200);
  const int32_t zps[] = {0, 128, 255, 3, 77, 200};
  for (const Variant& v : variants()) {
    for (int iter = 0; iter < 30; ++iter) {
      const int64_t m = dim(rng), n = dim(rng) + (iter % 3 == 0 ? 60 : 0), k = kdim(rng);
      const Out out = kOuts[iter % 5];
      Problem p = make(m, n, k, zps[iter % 6], out, rng);
      const auto want = run_ref(p);
      const BForm form = static_cast<BForm>(iter % 3);
      expect_same(run_packed(v, p, form, 1, iter % 2 == 0), want, p, describe(v, p, "random"));
    }
  }
}

TEST(QgemmKernels, TailsOfEveryTileSize) {
  std::mt19937 rng(7);
  for (const Variant& v : variants()) {
    const QgemmUkernel& uk = qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot);
    const int64_t ms[] = {1, uk.mr - 1, uk.mr, uk.mr + 1, 2 * uk.mr + 3, 13};
    const int64_t ns[] = {1, uk.nr - 1, uk.nr, uk.nr + 1, 2 * uk.nr + 5, 31};
    const int64_t ks[] = {1, 2, 3, 4, 5, 7, 8, 17, 61};
    int i = 0;
    for (int64_t m : ms)
      for (int64_t n : ns) {
        if (m < 1 || n < 1) continue;
        const int64_t k = ks[i % 9];
        Problem p = make(m, n, k, (i * 37) % 256, kOuts[i % 5], rng);
        expect_same(run_packed(v, p, static_cast<BForm>(i % 3), 1, true), run_ref(p), p, describe(v, p, "tail"));
        ++i;
      }
  }
}

// K larger than one cache block: the int32 sums go through the scratch accumulator.
TEST(QgemmKernels, SplitKPrimesAndThreads) {
  std::mt19937 rng(99);
  const int64_t shapes[][3] = {{17, 53, 1031}, {31, 97, 2053}, {8, 48, 4096}, {61, 7, 1500}, {5, 211, 733}};
  for (const Variant& v : variants()) {
    int i = 0;
    for (const auto& s : shapes) {
      Problem p = make(s[0], s[1], s[2], i == 0 ? 255 : (i * 61) % 256, kOuts[i % 5], rng);
      const QgemmPlan plan = qgemm_plan(qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot), nullptr, p.m, p.n, p.k, 1);
      if (s[2] >= 2000) {
        EXPECT_TRUE(plan.split_k()) << v.name << " k=" << s[2];
      }
      const auto want = run_ref(p);
      const auto one = run_packed(v, p, static_cast<BForm>(i % 3), 1, false);
      const auto three = run_packed(v, p, static_cast<BForm>(i % 3), 3, false);
      expect_same(one, want, p, describe(v, p, "split-k 1 thread"));
      expect_same(three, one, p, describe(v, p, "split-k 3 threads vs 1"));
      ++i;
    }
  }
}

TEST(QgemmKernels, ThreadCountDoesNotChangeResults) {
  std::mt19937 rng(5);
  for (const Variant& v : variants()) {
    // Wide N (split over N) and narrow N with many rows (split over M).
    for (const auto& s : {std::vector<int64_t>{37, 500, 300}, std::vector<int64_t>{300, 5, 150}}) {
      Problem p = make(s[0], s[1], s[2], 128, Out::kU8Residual, rng);
      const auto want = run_ref(p);
      expect_same(run_packed(v, p, BForm::kRaw, 1, true), want, p, describe(v, p, "1 thread"));
      expect_same(run_packed(v, p, BForm::kRaw, 3, true), want, p, describe(v, p, "3 threads"));
    }
  }
}

TEST(QgemmKernels, ExtremeValues) {
  std::mt19937 rng(3);
  struct Case {
    int wv, bv, zb;
  };
  // all 255 x all -127 (the largest |acc| of the scheme), all 0, +127 x 255 ...
  const Case cases[] = {{-127, 255, 0}, {127, 255, 0}, {-128, 255, 0}, {-127, 0, 255},
                        {127, 0, 0},    {0, 255, 128}, {-127, 255, 255}, {127, 128, 128}};
  for (const Variant& v : variants()) {
    for (const Case& c : cases)
      for (Out out : {Out::kU8, Out::kF32}) {
        Problem p = make(11, 53, 4099, c.zb, out, rng);
        std::fill(p.w.begin(), p.w.end(), static_cast<int8_t>(c.wv));
        std::fill(p.b.begin(), p.b.end(), static_cast<uint8_t>(c.bv));
        const auto want = run_ref(p);
        expect_same(run_packed(v, p, BForm::kRaw, 1, true), want, p,
                    describe(v, p, ("w=" + std::to_string(c.wv) + " b=" + std::to_string(c.bv)).c_str()));
      }
  }
}

// Scales of 0.5 and 0.25 put many values exactly half-way between two
// integers: round-to-nearest-even must agree on every ISA.
TEST(QgemmKernels, HalfwayRounding) {
  std::mt19937 rng(11);
  for (const Variant& v : variants()) {
    Problem p = make(9, 77, 3, 7, Out::kU8, rng);
    for (size_t i = 0; i < p.scale.size(); ++i) p.scale[i] = (i % 2 == 0) ? 0.5f : -0.25f;
    p.ep.bias = nullptr;
    p.ep.out_zp = 128;
    expect_same(run_packed(v, p, BForm::kRaw, 1, true), run_ref(p), p, describe(v, p, "half-way"));
  }
}

TEST(QgemmKernels, RefMatchesHandComputedValues) {
  // W = [[1, -2], [127, 127]], B = [[10, 0], [5, 255]] (zb = 5): acc = [[5, -505], [635, 31115]].
  const int8_t w[] = {1, -2, 127, 127};
  const uint8_t b[] = {10, 0, 5, 255};
  const float scale[] = {1.f, 0.01f};
  uint8_t c[4] = {};
  QgemmEpilogue ep;
  ep.c = c;
  ep.ldc = 2;
  ep.scale = scale;
  ep.out_zp = 10;
  qgemm_ref(2, 2, 2, w, 2, b, 2, false, 5, ep);
  // acc row 0: 1*5 - 2*0 = 5, 1*(-5) - 2*250 = -505 -> clamp to -10 -> 0.
  EXPECT_EQ(int{c[0]}, 15);
  EXPECT_EQ(int{c[1]}, 0);
  // row 1: 127*5 + 0 = 635 * 0.01 = 6.35 -> 6 + 10; 127*(-5) + 127*250 = 31115 * 0.01 = 311.15 -> 255.
  EXPECT_EQ(int{c[2]}, 16);
  EXPECT_EQ(int{c[3]}, 255);
}

}  // namespace
}  // namespace synet
