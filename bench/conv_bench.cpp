// FP32 convolution layers of our acceptance models, through the Conv op's
// create() (so each runs the algorithm the runtime picks), per kernel set
// and thread count. Reports milliseconds, "effective" GFLOP/s = 2 x direct
// MACs / time (what a direct convolution would need to match), and that as
// % of the FMA peak measured at start. Winograd can exceed 100 %: it does
// fewer multiplies than the direct count.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "bench_main.h"
#include "bench_layers.h"
#include "fma_peak.h"
#include "platform/cpu_features.h"
#include "graph.h"
#include "ops/op_def.h"
#include "thread_pool.h"

namespace synet::bench {
namespace {

FmaPeak g_peak;

void BM_Conv(benchmark::State& state, Layer l, IsaLevel isa) {
  const int threads = static_cast<int>(state.range(0));
  const ConvParams cp = conv_params(l);
  const int64_t pad = cp.pad_top, oh = cp.out_h, ow = cp.out_w;
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  auto rand_vec = [&](int64_t n) {
    std::vector<float> v(static_cast<size_t>(n));
    for (float& x : v) x = d(rng);
    return v;
  };
  std::vector<float> x = rand_vec(l.c * l.h * l.w), w = rand_vec(l.oc * (l.c / l.group) * l.k * l.k),
                     b = rand_vec(l.oc), y(static_cast<size_t>(l.oc * oh * ow));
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
  node.set_attr_ints("pads", {pad, pad, pad, pad});
  node.set_attr_ints("strides", {l.stride, l.stride});
  node.set_attr_ints("dilations", {l.dil, l.dil});
  node.set_attr_int("group", l.group);
  node.set_attr_string("activation", "relu");
  const TensorInfo* ins[] = {&tx, &tw, &tb};
  TensorInfo* outs[] = {&ty};
  NodeView v{node, ins, outs};
  const OpDef* def = find_op_def(OpType::kConv);
  if (!def->infer(v).ok()) {
    state.SkipWithError("infer failed");
    return;
  }
  KernelConfig cfg;
  cfg.num_threads = threads;
  cfg.isa = isa;
  cfg.cpu = &cpu_features();
  auto k = def->create(v, cfg);
  if (!k.ok()) {
    state.SkipWithError("create failed");
    return;
  }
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
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    (void)kernel->run(args);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::DoNotOptimize(y.data());
    benchmark::ClobberMemory();
  }
  const double macs = static_cast<double>(l.oc * oh * ow * (l.c / l.group) * l.k * l.k);
  const double gflops = 2.0 * macs * static_cast<double>(state.iterations()) / seconds * 1e-9;
  state.counters["eff_GFLOPs"] = gflops;
  state.counters["eff_pct_peak"] = gflops / peak_gflops(g_peak, threads) * 100.0;
  state.SetLabel(kernel->name());
}

void register_all() {
  for (const Layer& l : kBenchLayers)
    for (IsaLevel isa : {IsaLevel::kAvx512, IsaLevel::kAvx2, IsaLevel::kNeon}) {
      if (!isa_supported(isa, cpu_features())) continue;
      const std::string name = std::string("conv/") + l.name + "/" + isa_name(isa);
      benchmark::RegisterBenchmark(name.c_str(), BM_Conv, l, isa)
          ->Arg(1)
          ->Arg(2)
          ->UseRealTime()
          ->Unit(benchmark::kMillisecond);
    }
}

}  // namespace
}  // namespace synet::bench

int main(int argc, char** argv) {
  return synet::bench::run_benchmarks(argc, argv, &synet::bench::g_peak, synet::bench::register_all);
}
