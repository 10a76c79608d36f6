// Packed FP32 GEMM on the shapes of our models, per kernel set and thread
// count: GFLOP/s and % of the FMA peak measured at start (fma_peak.h).
//   conv1x1  : 1x1 conv 1024->256 @30x40   M=256 K=1024 N=1200 (W packed, X raw)
//   vit_qkv  : ViT linear 197x768x768      M=197 K=768  N=768  (X raw, W packed)
//   vit_fc1  : ViT MLP up   197x768->3072  M=197 K=768  N=3072
//   vit_fc2  : ViT MLP down 197x3072->768  M=197 K=3072 N=768
// sgemm_cold/... runs the same GEMMs with the packed weights rotated over
// enough copies to exceed twice the last-level cache, so every run reads
// them from DRAM, as a whole model does (vit_b16 streams 346 MB of weights
// per run); the gap to sgemm/... is what weight streaming costs.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <random>
#include <vector>

#include "common/sgemm.h"
#include "bench_main.h"
#include "fma_peak.h"
#include "platform/cpu_features.h"
#include "thread_pool.h"

namespace synet::bench {
namespace {

FmaPeak g_peak;

struct Shape3 {
  const char* name;
  int64_t m, k, n;
  bool a_is_weight;  // conv: A = weights (packed once); linear: B = weights
};

constexpr Shape3 kShapes[] = {
    {"conv1x1_1024to256_30x40", 256, 1024, 1200, true},
    {"vit_197x768x768", 197, 768, 768, false},
    {"vit_fc1_197x768x3072", 197, 768, 3072, false},
    {"vit_fc2_197x3072x768", 197, 3072, 768, false},
};



void BM_Sgemm(benchmark::State& state, Shape3 s, IsaLevel isa, bool cold) {
  if (!isa_supported(isa, cpu_features())) {
    state.SkipWithError("CPU lacks this kernel set");
    return;
  }
  const int threads = static_cast<int>(state.range(0));
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> a(static_cast<size_t>(s.m * s.k)), b(static_cast<size_t>(s.k * s.n));
  for (float& x : a) x = d(rng);
  for (float& x : b) x = d(rng);
  std::vector<float> c(static_cast<size_t>(s.m * s.n)), bias(static_cast<size_t>(s.a_is_weight ? s.m : s.n), 0.1f);
  // The blocking the runtime uses: linear layers (B the weights) take sgemm_plan_linear.
  const SgemmPlan plan = s.a_is_weight ? sgemm_plan(isa, &cpu_features(), s.m, s.n, s.k, threads)
                                       : sgemm_plan_linear(isa, &cpu_features(), s.m, s.n, s.k, threads);
  const size_t w_floats = s.a_is_weight ? plan.packed_a_floats() : plan.packed_b_floats();
  const size_t llc = std::max<size_t>(cpu_features().l3_bytes, size_t{32} << 20);
  const size_t copies = cold ? (2 * llc) / (w_floats * sizeof(float)) + 1 : 1;
  AlignedFloats packed(w_floats * copies);
  SgemmOperand ao{a.data(), s.k, false, false}, bo{b.data(), s.n, false, false};
  if (s.a_is_weight) {
    sgemm_pack_a(plan, a.data(), s.k, false, packed.data());
  } else {
    sgemm_pack_b(plan, b.data(), s.n, false, 1.f, packed.data());
  }
  for (size_t i = 1; i < copies; ++i)
    std::copy(packed.data(), packed.data() + w_floats, packed.data() + i * w_floats);
  size_t turn = 0;
  SgemmEpilogue ep;  // bias + ReLU, as the models run them
  (s.a_is_weight ? ep.row_bias : ep.col_bias) = bias.data();
  ep.act = ConvActivation::kRelu;
  AlignedFloats scratch(plan.scratch_bytes() / sizeof(float) + 16);
  ThreadPool pool(threads);
  // Timed by hand as well, so the counters are plain numbers (not "/s").
  double seconds = 0;
  for (auto _ : state) {
    const SgemmOperand w{packed.data() + (turn++ % copies) * w_floats, 0, false, true};
    (s.a_is_weight ? ao : bo) = w;
    const auto t0 = std::chrono::steady_clock::now();
    sgemm_run(plan, ao, bo, c.data(), s.n, ep, scratch.data(), &pool);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  const double flops = 2.0 * static_cast<double>(s.m * s.n * s.k);
  const double gflops = flops * static_cast<double>(state.iterations()) / seconds * 1e-9;
  state.counters["GFLOPs"] = gflops;
  state.counters["pct_peak"] = gflops / peak_gflops(g_peak, threads) * 100.0;
  state.counters["weight_copies"] = static_cast<double>(copies);
  state.SetLabel(plan.uk.name);
}

void register_all() {
  const IsaLevel isas[] = {IsaLevel::kAvx512, IsaLevel::kAvx2, IsaLevel::kNeon, IsaLevel::kScalar};
  for (const Shape3& s : kShapes)
    for (IsaLevel isa : isas) {
      if (!isa_supported(isa, cpu_features())) continue;
      const std::string name = std::string("sgemm/") + s.name + "/" + isa_name(isa);
      auto* b = benchmark::RegisterBenchmark(name.c_str(), BM_Sgemm, s, isa, false)->Arg(1)->Arg(2)->UseRealTime();
      b->Unit(benchmark::kMillisecond);
      if (isa == IsaLevel::kScalar) {
        b->Iterations(2);  // the portable kernel is slow; keep the run short
        continue;
      }
      const std::string cold = std::string("sgemm_cold/") + s.name + "/" + isa_name(isa);
      benchmark::RegisterBenchmark(cold.c_str(), BM_Sgemm, s, isa, true)
          ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
    }
}

}  // namespace
}  // namespace synet::bench

int main(int argc, char** argv) {
  return synet::bench::run_benchmarks(argc, argv, &synet::bench::g_peak, synet::bench::register_all);
}
