#include "vnni_peak.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <thread>
#include <vector>

#if defined(__x86_64__)
#include <immintrin.h>
#endif
#include <ctime>

namespace synet::bench {

namespace {

// 16 independent chains: latency (~4) x 2 pipes x 2, as fma_peak.cpp.
constexpr int kChains = 16;

#if defined(__x86_64__)
__attribute__((target("avx512f,avx512vnni"))) int64_t run_avx512vnni(int64_t iters) {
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
  return out[0];
}

__attribute__((target("avx2,avxvnni"))) int64_t run_avxvnni(int64_t iters) {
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
  return out[0];
}
#endif

struct Loop {
  const char* isa;
  int64_t (*fn)(int64_t);
  int macs;  // per instruction
};

Loop pick_loop() {
#if defined(__x86_64__)
  if (__builtin_cpu_supports("avx512vnni")) return {"avx512 vnni", run_avx512vnni, 64};
  if (__builtin_cpu_supports("avxvnni")) return {"avx-vnni", run_avxvnni, 32};
#endif
  return {"none", nullptr, 0};
}

std::atomic<int64_t> g_sink{0};

double measure(const Loop& loop, int threads, double seconds) {
  using clock = std::chrono::steady_clock;
  int64_t iters = 1 << 16;
  for (;;) {
    const auto t0 = clock::now();
    g_sink = g_sink + loop.fn(iters);
    const double dt = std::chrono::duration<double>(clock::now() - t0).count();
    if (dt > seconds / 4) {
      iters = static_cast<int64_t>(static_cast<double>(iters) * seconds / dt);
      break;
    }
    iters *= 2;
  }
  std::vector<double> g(static_cast<size_t>(threads));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      const auto t0 = clock::now();
      g_sink = g_sink + loop.fn(iters);
      const double dt = std::chrono::duration<double>(clock::now() - t0).count();
      g[static_cast<size_t>(t)] = static_cast<double>(iters) * kChains * loop.macs * 2 / dt * 1e-9;
    });
  for (auto& th : pool) th.join();
  double sum = 0;
  for (double x : g) sum += x;
  return sum;
}

}  // namespace

double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

DotPeak measure_dot_peak(double seconds) {
  const Loop loop = pick_loop();
  DotPeak p;
  p.isa = loop.isa;
  if (loop.fn == nullptr) return p;
  constexpr int kRuns = 5;  // best of several: preemption only ever lowers a run
  for (int r = 0; r < kRuns; ++r) {
    p.gops_1t = std::max(p.gops_1t, measure(loop, 1, seconds / kRuns));
    if (std::thread::hardware_concurrency() >= 2) p.gops_2t = std::max(p.gops_2t, measure(loop, 2, seconds / kRuns));
  }
  for (int r = 0; r < kRuns; ++r) {
    constexpr int64_t kIters = 1 << 20;
    const double t0 = thread_cpu_seconds();
    g_sink = g_sink + loop.fn(kIters);
    const double dt = thread_cpu_seconds() - t0;
    if (dt > 0) p.gops_cpu_1t = std::max(p.gops_cpu_1t, static_cast<double>(kIters) * kChains * loop.macs * 2 / dt * 1e-9);
  }
  return p;
}

double peak_gops(const DotPeak& p, int threads) {
  if (threads <= 1) return p.gops_1t;
  if (p.gops_2t == 0) return p.gops_1t * threads;
  return p.gops_2t * threads / 2.0;
}

}  // namespace synet::bench
