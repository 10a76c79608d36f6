// INT8 linear layer (kernels/common/qlinear.*: the QGEMM micro-kernels with
// activations in A, token-major output) against qlinear_ref for every
// micro-kernel this CPU runs, fallbacks included: exact equality over random
// and prime shapes, tails, split K, zero points, every output form, extreme
// values and 1 vs 3 threads.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "common/qlinear.h"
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
  int64_t t = 1, f = 1, k = 1;
  std::vector<uint8_t> x, res;
  std::vector<int8_t> w;
  std::vector<float> scale, bias;
  int32_t x_zp = 0;
  QgemmEpilogue ep;
};

Problem make(int64_t t, int64_t f, int64_t k, int32_t x_zp, int kind, std::mt19937& rng) {
  Problem p;
  p.t = t;
  p.f = f;
  p.k = k;
  p.x_zp = x_zp;
  std::uniform_int_distribution<int> bd(0, 255), wd(-127, 127);
  p.x.resize(static_cast<size_t>(t * k));
  p.w.resize(static_cast<size_t>(f * k));
  p.res.resize(static_cast<size_t>(t * f));
  for (auto& v : p.x) v = static_cast<uint8_t>(bd(rng));
  for (auto& v : p.w) v = static_cast<int8_t>(wd(rng));
  for (auto& v : p.res) v = static_cast<uint8_t>(bd(rng));
  std::uniform_real_distribution<float> sd(0.3f, 3.f), bias_d(-20.f, 20.f);
  const float unit = 50.f / (std::sqrt(static_cast<float>(k)) * 73.f * 74.f);
  for (int64_t j = 0; j < f; ++j) {
    p.scale.push_back(sd(rng) * unit * (j % 5 == 2 ? -1.f : 1.f));
    p.bias.push_back(bias_d(rng));
  }
  p.ep.scale = p.scale.data();
  p.ep.bias = f % 2 == 0 ? p.bias.data() : nullptr;
  p.ep.out_zp = 1 + static_cast<int32_t>(rng() % 250);
  if (kind == 1) p.ep.out_min = p.ep.out_zp;
  if (kind == 2) {
    p.ep.residual = p.res.data();
    p.ep.ld_residual = f;
    p.ep.res_zp = static_cast<int32_t>(rng() % 256);
    p.ep.res_scale = 0.41f;
  }
  if (kind >= 3) p.ep.out = QOutType::kF32;
  p.ep.relu = kind == 4;
  return p;
}

size_t out_bytes(const Problem& p) {
  return static_cast<size_t>(p.t * p.f) * (p.ep.out == QOutType::kF32 ? sizeof(float) : 1);
}

std::vector<uint8_t> run_ref(const Problem& p) {
  std::vector<uint8_t> y(out_bytes(p), 0xCD);
  QgemmEpilogue ep = p.ep;
  ep.c = y.data();
  ep.ldc = p.f;
  qlinear_ref(p.t, p.f, p.k, p.x.data(), p.k, p.x_zp, p.w.data(), p.k, ep);
  return y;
}

// trans_w: pack the weights from a transposed copy ([K][F], attention's V)
// into caller memory, as a per-run operand would be.
std::vector<uint8_t> run_fast(const Variant& v, const Problem& p, int threads, bool real_cpu, bool trans_w = false) {
  const QgemmPlan plan = qgemm_plan(qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot),
                                    real_cpu ? &cpu_features() : nullptr, p.t, p.f, p.k, threads);
  QlinearWeights owned;
  QlinearWeightsView w;
  std::vector<int8_t> wt(p.w.size());
  Scratch packed(qlinear_packed_bytes(plan) + 64);
  if (trans_w) {
    for (int64_t f = 0; f < p.f; ++f)
      for (int64_t q = 0; q < p.k; ++q) wt[static_cast<size_t>(q * p.f + f)] = p.w[static_cast<size_t>(f * p.k + q)];
    void* dst = reinterpret_cast<void*>((reinterpret_cast<uintptr_t>(packed.get()) + 63) & ~uintptr_t{63});
    w = qlinear_pack_weights_into(plan, wt.data(), p.f, p.x_zp, true, dst);
  } else {
    owned = qlinear_pack_weights(plan, p.w.data(), p.k, p.x_zp);
    w = owned.view;
  }
  std::vector<uint8_t> y(out_bytes(p), 0xCD);
  QgemmEpilogue ep = p.ep;
  ep.c = y.data();
  ep.ldc = p.f;
  Scratch scratch(qlinear_scratch_bytes(plan) + 64);
  auto* s = reinterpret_cast<std::byte*>((reinterpret_cast<uintptr_t>(scratch.get()) + 63) & ~uintptr_t{63});
  ThreadPool pool(threads);
  qlinear_run(plan, w, p.x.data(), p.k, ep, s, &pool);
  return y;
}

void check(const Variant& v, const Problem& p, int threads, bool real_cpu, const char* what, bool trans_w = false) {
  std::ostringstream os;
  PrintTo(v.isa, &os);
  os << "/" << v.name << " t=" << p.t << " f=" << p.f << " k=" << p.k << " zx=" << p.x_zp << " threads "
     << threads << " " << what;
  const auto want = run_ref(p);
  const auto got = run_fast(v, p, threads, real_cpu, trans_w);
  ASSERT_EQ(got.size(), want.size()) << os.str();
  const size_t elem = p.ep.out == QOutType::kF32 ? 4 : 1;
  size_t bad = 0;
  for (size_t i = 0; i < want.size() / elem; ++i)
    if (std::memcmp(got.data() + i * elem, want.data() + i * elem, elem) != 0 && bad++ < 3)
      ADD_FAILURE() << os.str() << ": element " << i << " differs";
  EXPECT_EQ(bad, 0u) << os.str();
}

TEST(QlinearKernels, RandomShapesEveryOutputForm) {
  std::mt19937 rng(21);
  std::uniform_int_distribution<int64_t> dim(1, 70), kdim(1, 150);
  const int32_t zps[] = {0, 128, 255, 9, 140};
  for (const Variant& v : variants())
    for (int iter = 0; iter < 25; ++iter) {
      Problem p = make(dim(rng), dim(rng) + (iter % 3 == 0 ? 50 : 0), kdim(rng), zps[iter % 5], iter % 5, rng);
      check(v, p, 1 + 2 * (iter % 2), iter % 2 == 0, "random");
    }
}

TEST(QlinearKernels, TailsSplitKAndThreads) {
  std::mt19937 rng(22);
  for (const Variant& v : variants()) {
    const QgemmUkernel& uk = qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot);
    int i = 0;
    for (int64_t t : {int64_t{1}, int64_t{uk.mr - 1}, int64_t{uk.mr + 1}, int64_t{197}})
      for (int64_t f : {int64_t{1}, int64_t{uk.nr - 1}, int64_t{uk.nr + 1}, int64_t{97}}) {
        if (t < 1 || f < 1) continue;
        const int64_t k = (i % 3 == 0) ? 2053 : 3 + 7 * i;  // 2053: several K blocks with the default caches
        Problem p = make(t, f, k, (i * 53) % 256, i % 5, rng);
        check(v, p, 1, false, "tail");
        check(v, p, 3, false, "tail 3 threads");
        ++i;
      }
  }
}

TEST(QlinearKernels, ExtremeValues) {
  std::mt19937 rng(23);
  const int cases[][3] = {{255, -127, 0}, {255, 127, 0}, {255, -128, 0}, {0, -127, 255}, {128, 127, 128}};
  for (const Variant& v : variants())
    for (const auto& c : cases) {
      Problem p = make(13, 51, 4099, c[2], 0, rng);
      std::fill(p.x.begin(), p.x.end(), static_cast<uint8_t>(c[0]));
      std::fill(p.w.begin(), p.w.end(), static_cast<int8_t>(c[1]));
      check(v, p, 1, true, "extreme");
    }
}

// Attention's two products with the second operand packed per run: Q·Kᵀ
// (K token-major = the weights layout) and P·V (V [tokens][d] = transposed).
TEST(QlinearKernels, AttentionOperandsPackedPerRun) {
  std::mt19937 rng(24);
  for (const Variant& v : variants()) {
    Problem qk = make(197, 197, 64, 128, 0, rng);  // S = Q·Kᵀ: K = d = 64
    check(v, qk, 3, true, "q.k^T");
    Problem pv = make(197, 64, 197, 0, 3, rng);  // Y = P·V: K = tokens, probabilities with zero point 0
    check(v, pv, 1, true, "p.v (V transposed)", true);
    Problem odd = make(13, 29, 37, 77, 2, rng);
    check(v, odd, 3, false, "odd, transposed", true);
  }
}

}  // namespace
}  // namespace synet
