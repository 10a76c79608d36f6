#include "fma_peak.h"

#include <cstdint>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "peak_loop.h"

namespace synet::bench {

namespace {

// 16 independent chains: enough to cover FMA latency (4) x 2 pipes x 2.
constexpr int kChains = 16;

#if defined(__x86_64__)
__attribute__((target("avx512f"))) double run_avx512(int64_t iters) {
  __m512 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_ps(static_cast<float>(i) * 1e-3f);
  const __m512 mul = _mm512_set1_ps(0.999999f), add = _mm512_set1_ps(1e-7f);
  for (int64_t it = 0; it < iters; ++it)
#pragma GCC unroll 16
    for (int i = 0; i < kChains; ++i) acc[i] = _mm512_fmadd_ps(acc[i], mul, add);
  __m512 s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm512_add_ps(s, acc[i]);
  // A store, not _mm512_reduce_add_ps: GCC 12 warns inside that intrinsic.
  alignas(64) float out[16];
  _mm512_store_ps(out, s);
  return static_cast<double>(out[0]);
}

__attribute__((target("avx2,fma"))) double run_avx2(int64_t iters) {
  __m256 acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm256_set1_ps(static_cast<float>(i) * 1e-3f);
  const __m256 mul = _mm256_set1_ps(0.999999f), add = _mm256_set1_ps(1e-7f);
  for (int64_t it = 0; it < iters; ++it)
#pragma GCC unroll 16
    for (int i = 0; i < kChains; ++i) acc[i] = _mm256_fmadd_ps(acc[i], mul, add);
  alignas(32) float out[8];
  __m256 s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm256_add_ps(s, acc[i]);
  _mm256_store_ps(out, s);
  return static_cast<double>(out[0]);
}
#endif

// Portable fallback (the compiler may or may not vectorise it).
double run_scalar(int64_t iters) {
  float acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = static_cast<float>(i) * 1e-3f;
  for (int64_t it = 0; it < iters; ++it)
    for (int i = 0; i < kChains; ++i) acc[i] = acc[i] * 0.999999f + 1e-7f;
  double s = 0;
  for (float a : acc) s += a;
  return s;
}

struct Loop {
  const char* isa;
  PeakLoopFn fn;
  int lanes;
};

Loop pick_loop() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512f")) return {"avx512", run_avx512, 16};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return {"avx2", run_avx2, 8};
#endif
  return {"scalar", run_scalar, 1};
}

}  // namespace

FmaLoop fma_loop() {
  const Loop loop = pick_loop();
  return {loop.isa, loop.fn, static_cast<double>(kChains) * loop.lanes * 2};
}

FmaPeak measure_fma_peak(double seconds) {
  const FmaLoop loop = fma_loop();
  FmaPeak p;
  p.isa = loop.isa;
  const PeakResult r = measure_peak_loop(loop.fn, loop.flops_per_iter * 1e-9, seconds);
  p.gflops_1t = r.per_s_1t;
  p.gflops_2t = r.per_s_2t;
  return p;
}

double peak_gflops(const FmaPeak& p, int threads) { return peak_for_threads({p.gflops_1t, p.gflops_2t}, threads); }

}  // namespace synet::bench
