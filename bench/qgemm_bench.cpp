// INT8 (u8 x s8) kernels on the KERNEL-ANCHORS.md layers, per micro-kernel
// and thread count: milliseconds, GOP/s (2 x MACs / time) and % of the
// vpdpbusd peak measured at start (vnni_peak.h), next to the FP32 time of the
// same layer through the runtime's FP32 path (Conv op / packed SGEMM, best
// kernel set) and the FP32 / INT8 time ratio. Counters use the best
// iteration (and the best of several FP32 runs): see best_ms.
//   conv layers: qconv_create + qconv_run (weights packed once), bias + ReLU
//   qgemm/vit_*:   Y^T[out, tokens] = W[out, in] x X^T, X token-major (B transposed)
//   qlinear/vit_*: Y[tokens, out] = X x W^T (common/qlinear.h, the layout a
//                  transformer wants)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_layers.h"
#include "bench_main.h"
#include "common/qconv.h"
#include "common/qgemm.h"
#include "common/qlinear.h"
#include "common/sgemm.h"
#include "fma_peak.h"
#include "graph.h"
#include "ops/op_def.h"
#include "platform/cpu_features.h"
#include "thread_pool.h"
#include "vnni_peak.h"

namespace synet::bench {
namespace {

FmaPeak g_peak;
DotPeak g_dot;

struct Gemm {
  const char* name;
  int64_t m, n, k;  // m = output features (weights), n = tokens
};

constexpr Gemm kGemms[] = {
    {"vit_197x768x768", 768, 197, 768},
    {"vit_fc1_197x768x3072", 3072, 197, 768},
    {"vit_fc2_197x3072x768", 768, 197, 3072},
};

struct Variant {
  IsaLevel isa;
  bool allow_dot;
};

using Clock = std::chrono::steady_clock;

// Best of `runs` (after a warm-up): on this shared machine preemption only
// ever makes a run slower, so the minimum is the closest to the kernel's
// own speed (the peaks are measured the same way).
template <class Fn>
double best_ms(Fn&& fn, int runs) {
  double best = 1e300;
  fn();
  for (int r = 0; r < runs; ++r) {
    const auto t0 = Clock::now();
    fn();
    best = std::min(best, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  return best;
}

// FP32 time of the layer through the Conv op's create() (the algorithm the
// runtime picks), measured once per layer and thread count.
double fp32_conv_ms(const Layer& l, int threads) {
  static std::map<std::pair<std::string, int>, double> cache;
  const auto key = std::make_pair(std::string(l.name), threads);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  const ConvParams p = conv_params(l);
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  auto rand_vec = [&](int64_t n) {
    std::vector<float> v(static_cast<size_t>(n));
    for (float& x : v) x = d(rng);
    return v;
  };
  std::vector<float> x = rand_vec(l.c * l.h * l.w), w = rand_vec(l.oc * (l.c / l.group) * l.k * l.k),
                     b = rand_vec(l.oc), y(static_cast<size_t>(l.oc * p.out_h * p.out_w));
  TensorInfo tx, tw, tb, ty;
  tx.dtype = tw.dtype = tb.dtype = DType::kFloat32;
  tx.shape = Shape{1, l.c, l.h, l.w};
  tw.shape = Shape{l.oc, l.c / l.group, l.k, l.k};
  tb.shape = Shape{l.oc};
  tw.kind = tb.kind = TensorKind::kConstant;
  tw.data = reinterpret_cast<const std::byte*>(w.data());
  tb.data = reinterpret_cast<const std::byte*>(b.data());
  Node node;
  node.op = OpType::kConv;
  node.set_attr_ints("pads", {p.pad_top, p.pad_left, p.pad_top, p.pad_left});
  node.set_attr_ints("strides", {l.stride, l.stride});
  node.set_attr_ints("dilations", {l.dil, l.dil});
  node.set_attr_int("group", l.group);
  node.set_attr_string("activation", "relu");
  const TensorInfo* ins[] = {&tx, &tw, &tb};
  TensorInfo* outs[] = {&ty};
  NodeView v{node, ins, outs};
  const OpDef* def = find_op_def(OpType::kConv);
  double ms = 0;
  if (def->infer(v).ok()) {
    KernelConfig cfg;
    cfg.num_threads = threads;
    cfg.isa = best_isa(cpu_features());
    cfg.cpu = &cpu_features();
    auto k = def->create(v, cfg);
    if (k.ok()) {
      std::unique_ptr<Kernel> kernel = std::move(*k);
      std::vector<float> scratch(kernel->scratch_bytes() / sizeof(float) + 16);
      TensorRef in_refs[] = {{DType::kFloat32, tx.shape, x.data()},
                             {DType::kFloat32, tw.shape, w.data()},
                             {DType::kFloat32, tb.shape, b.data()}};
      TensorRef out_ref{DType::kFloat32, ty.shape, y.data()};
      ThreadPool pool(threads);
      KernelArgs args;
      args.inputs = in_refs;
      args.outputs = std::span<const TensorRef>(&out_ref, 1);
      args.scratch = scratch.data();
      args.pool = &pool;
      ms = best_ms([&] { (void)kernel->run(args); }, 5);
    }
  }
  cache[key] = ms;
  return ms;
}

double fp32_gemm_ms(const Gemm& g, int threads) {
  static std::map<std::pair<std::string, int>, double> cache;
  const auto key = std::make_pair(std::string(g.name), threads);
  if (auto it = cache.find(key); it != cache.end()) return it->second;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> a(static_cast<size_t>(g.m * g.k)), b(static_cast<size_t>(g.k * g.n));
  for (float& x : a) x = d(rng);
  for (float& x : b) x = d(rng);
  std::vector<float> c(static_cast<size_t>(g.m * g.n)), bias(static_cast<size_t>(g.m), 0.1f);
  const IsaLevel isa = best_isa(cpu_features());
  const SgemmPlan plan = sgemm_plan(isa, &cpu_features(), g.m, g.n, g.k, threads);
  AlignedFloats packed(plan.packed_a_floats());
  sgemm_pack_a(plan, a.data(), g.k, false, packed.data());
  const SgemmOperand ao{packed.data(), 0, false, true}, bo{b.data(), g.k, true, false};
  SgemmEpilogue ep;
  ep.row_bias = bias.data();
  AlignedFloats scratch(plan.scratch_bytes() / sizeof(float) + 16);
  ThreadPool pool(threads);
  const double ms = best_ms([&] { sgemm_run(plan, ao, bo, c.data(), g.n, ep, scratch.data(), &pool); }, 9);
  cache[key] = ms;
  return ms;
}

// Times one iteration of the benchmark loop; keeps the best.
// Also keeps the best thread-CPU time of an iteration (meaningful with one
// thread: the work all runs on the calling thread).
struct BestTimer {
  double best_ms = 1e300;
  double best_cpu_ms = 1e300;
  template <class Fn>
  void run(Fn&& fn) {
    const double c0 = thread_cpu_seconds();
    const auto t0 = Clock::now();
    fn();
    best_ms = std::min(best_ms, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    best_cpu_ms = std::min(best_cpu_ms, (thread_cpu_seconds() - c0) * 1e3);
  }
};

// GOP/s and % of peak from the best iteration (the "Time" column is the mean).
void report(benchmark::State& state, const BestTimer& timer, double macs, int threads, double fp32_ms) {
  const double int8_best_ms = timer.best_ms;
  // One thread: the same against the peak loop, both per second of the
  // thread's own CPU time, which preemption by other tenants does not inflate.
  if (threads == 1 && g_dot.gops_cpu_1t > 0)
    state.counters["pct_peak_cpu"] = 2.0 * macs / (timer.best_cpu_ms * 1e-3) * 1e-9 / g_dot.gops_cpu_1t * 100.0;
  const double gops = 2.0 * macs / (int8_best_ms * 1e-3) * 1e-9;
  state.counters["GOPs"] = gops;
  state.counters["pct_vnni_peak"] = g_dot.gops_1t > 0 ? gops / peak_gops(g_dot, threads) * 100.0 : 0.0;
  state.counters["int8_ms"] = int8_best_ms;
  state.counters["fp32_ms"] = fp32_ms;
  state.counters["fp32_over_int8"] = fp32_ms / int8_best_ms;
}

std::vector<uint8_t> rand_u8(int64_t n, std::mt19937& rng) {
  std::uniform_int_distribution<int> d(0, 255);
  std::vector<uint8_t> v(static_cast<size_t>(n));
  for (auto& x : v) x = static_cast<uint8_t>(d(rng));
  return v;
}

std::vector<int8_t> rand_s8(int64_t n, std::mt19937& rng) {
  std::uniform_int_distribution<int> d(-127, 127);
  std::vector<int8_t> v(static_cast<size_t>(n));
  for (auto& x : v) x = static_cast<int8_t>(d(rng));
  return v;
}

void BM_QConv(benchmark::State& state, Layer l, Variant var) {
  const int threads = static_cast<int>(state.range(0));
  const ConvParams p = conv_params(l);
  std::mt19937 rng(1);
  const auto x = rand_u8(l.c * l.h * l.w, rng);
  const auto w = rand_s8(l.oc * (l.c / l.group) * l.k * l.k, rng);
  std::vector<float> scale(static_cast<size_t>(l.oc), 1e-4f), bias(static_cast<size_t>(l.oc), 3.f);
  std::vector<uint8_t> y(static_cast<size_t>(l.oc * p.out_h * p.out_w));
  QConv conv;
  if (!qconv_create(p, w.data(), 128, var.isa, &cpu_features(), threads, &conv, var.allow_dot).ok()) {
    state.SkipWithError("qconv_create failed");
    return;
  }
  QgemmEpilogue ep;
  ep.c = y.data();
  ep.scale = scale.data();
  ep.bias = bias.data();
  ep.out_zp = 0;  // ReLU: the clamp at the zero point
  AlignedBytes scratch(conv.scratch_bytes() + 64);
  ThreadPool pool(threads);
  BestTimer timer;
  for (auto _ : state) {
    timer.run([&] { qconv_run(conv, x.data(), ep, scratch.data(), &pool); });
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  const double macs = static_cast<double>(l.oc * p.out_h * p.out_w * (l.c / l.group) * l.k * l.k);
  report(state, timer, macs, threads, fp32_conv_ms(l, threads));
  state.SetLabel(conv.name());
}

void BM_QGemm(benchmark::State& state, Gemm g, Variant var) {
  const int threads = static_cast<int>(state.range(0));
  std::mt19937 rng(1);
  const auto w = rand_s8(g.m * g.k, rng);
  const auto x = rand_u8(g.n * g.k, rng);  // token-major [n][k]
  std::vector<float> scale(static_cast<size_t>(g.m), 1e-4f), bias(static_cast<size_t>(g.m), 3.f);
  std::vector<uint8_t> y(static_cast<size_t>(g.m * g.n));
  const QgemmPlan plan = qgemm_plan(var.isa, &cpu_features(), g.m, g.n, g.k, threads, var.allow_dot);
  const QgemmWeights pw = qgemm_pack_weights(plan, w.data(), g.k, 128);
  const QgemmB b{x.data(), g.k, true, nullptr, nullptr};
  QgemmEpilogue ep;
  ep.c = y.data();
  ep.ldc = g.n;
  ep.scale = scale.data();
  ep.bias = bias.data();
  ep.out_zp = 128;
  AlignedBytes scratch(plan.scratch_bytes() + 64);
  ThreadPool pool(threads);
  BestTimer timer;
  for (auto _ : state) {
    timer.run([&] { qgemm_run(plan, pw, b, ep, scratch.data(), &pool); });
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  report(state, timer, static_cast<double>(g.m * g.n * g.k), threads, fp32_gemm_ms(g, threads));
  state.SetLabel(plan.uk.name);
}

void BM_QLinear(benchmark::State& state, Gemm g, Variant var) {
  const int threads = static_cast<int>(state.range(0));
  std::mt19937 rng(1);
  const auto w = rand_s8(g.m * g.k, rng);
  const auto x = rand_u8(g.n * g.k, rng);
  std::vector<float> scale(static_cast<size_t>(g.m), 1e-4f), bias(static_cast<size_t>(g.m), 3.f);
  std::vector<uint8_t> y(static_cast<size_t>(g.m * g.n));
  const QgemmPlan plan = qlinear_plan(var.isa, &cpu_features(), g.n, g.m, g.k, threads, var.allow_dot);
  const QlinearWeights pw = qlinear_pack_weights(plan, w.data(), g.k, 128);
  QgemmEpilogue ep;
  ep.c = y.data();
  ep.ldc = g.m;
  ep.scale = scale.data();
  ep.bias = bias.data();
  ep.out_zp = 128;
  AlignedBytes scratch(qlinear_scratch_bytes(plan) + 64);
  ThreadPool pool(threads);
  BestTimer timer;
  for (auto _ : state) {
    timer.run([&] { qlinear_run(plan, pw.view, x.data(), g.k, ep, scratch.data(), &pool); });
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  report(state, timer, static_cast<double>(g.m * g.n * g.k), threads, fp32_gemm_ms(g, threads));
  state.SetLabel(plan.uk.name);
}

void register_all() {
  std::vector<Variant> vars;
  for (IsaLevel isa : {IsaLevel::kAvx512, IsaLevel::kAvx2, IsaLevel::kNeon}) {
    if (!isa_supported(isa, cpu_features())) continue;
    for (bool dot : {true, false}) {
      const std::string name = qgemm_ukernel(isa, &cpu_features(), dot).name;
      if (!dot && name == qgemm_ukernel(isa, &cpu_features(), true).name) continue;
      vars.push_back({isa, dot});
    }
  }
  for (const Variant& v : vars) {
    const std::string uk = qgemm_ukernel(v.isa, &cpu_features(), v.allow_dot).name;
    const std::string tag = uk.substr(uk.rfind("__") + 2);
    for (const Layer& l : kBenchLayers)
      benchmark::RegisterBenchmark(("qconv/" + std::string(l.name) + "/" + tag).c_str(), BM_QConv, l, v)
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    for (const Gemm& g : kGemms) {
      benchmark::RegisterBenchmark(("qgemm/" + std::string(g.name) + "/" + tag).c_str(), BM_QGemm, g, v)
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
      benchmark::RegisterBenchmark(("qlinear/" + std::string(g.name) + "/" + tag).c_str(), BM_QLinear, g, v)
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
  }
}

void print_header() {
  g_dot = measure_dot_peak();
  std::printf("INT8 dot peak (%s): %.1f GOP/s on 1 thread, %.1f GOP/s on 2 threads, %.1f GOP per CPU-second\n",
              g_dot.isa, g_dot.gops_1t, g_dot.gops_2t, g_dot.gops_cpu_1t);
}

}  // namespace
}  // namespace synet::bench

int main(int argc, char** argv) {
  return synet::bench::run_benchmarks(argc, argv, &synet::bench::g_peak, synet::bench::register_all,
                                      synet::bench::print_header);
}
