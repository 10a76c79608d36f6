#include "vnni_peak.h"

#include <cstdint>

#if defined(__x86_64__)
#include <immintrin.h>
#endif

#include "peak_loop.h"

namespace synet::bench {

namespace {

// 16 independent chains: latency (~4) x 2 pipes x 2, as fma_peak.cpp.
constexpr int kChains = 16;

#if defined(__x86_64__)
__attribute__((target("avx512f,avx512vnni"))) double run_avx512vnni(int64_t iters) {
  __m512i acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm512_set1_epi32(i);
  const __m512i a = _mm512_set1_epi32(0x01020304), b = _mm512_set1_epi32(0x05060708);
  for (int64_t it = 0; it < iters; ++it)
#pragma GCC unroll 16
    for (int i = 0; i < kChains; ++i) acc[i] = _mm512_dpbusd_epi32(acc[i], a, b);
  __m512i s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm512_add_epi32(s, acc[i]);
  alignas(64) int32_t out[16];
  _mm512_store_si512(out, s);
  return static_cast<double>(out[0]);
}

__attribute__((target("avx2,avxvnni"))) double run_avxvnni(int64_t iters) {
  __m256i acc[kChains];
  for (int i = 0; i < kChains; ++i) acc[i] = _mm256_set1_epi32(i);
  const __m256i a = _mm256_set1_epi32(0x01020304), b = _mm256_set1_epi32(0x05060708);
  for (int64_t it = 0; it < iters; ++it)
#pragma GCC unroll 16
    for (int i = 0; i < kChains; ++i) acc[i] = _mm256_dpbusd_avx_epi32(acc[i], a, b);
  __m256i s = acc[0];
  for (int i = 1; i < kChains; ++i) s = _mm256_add_epi32(s, acc[i]);
  alignas(32) int32_t out[8];
  _mm256_store_si256(reinterpret_cast<__m256i*>(out), s);
  return static_cast<double>(out[0]);
}
#endif

struct Loop {
  const char* isa;
  PeakLoopFn fn;
  int macs;  // per instruction
};

Loop pick_loop() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512vnni")) return {"avx512 vnni", run_avx512vnni, 64};
  if (__builtin_cpu_supports("avxvnni")) return {"avx-vnni", run_avxvnni, 32};
#endif
  return {"none", nullptr, 0};
}

}  // namespace

DotPeak measure_dot_peak(double seconds) {
  const Loop loop = pick_loop();
  DotPeak p;
  p.isa = loop.isa;
  if (loop.fn == nullptr) return p;
  const double ops = static_cast<double>(kChains) * loop.macs * 2 * 1e-9;  // GOP per iteration
  const PeakResult r = measure_peak_loop(loop.fn, ops, seconds);
  p.gops_1t = r.per_s_1t;
  p.gops_2t = r.per_s_2t;
  p.gops_cpu_1t = measure_peak_loop_cpu_time(loop.fn, ops);
  return p;
}

double peak_gops(const DotPeak& p, int threads) { return peak_for_threads({p.gops_1t, p.gops_2t}, threads); }

}  // namespace synet::bench
