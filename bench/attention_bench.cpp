// One ViT-B/16 self-attention (12 heads, 197 tokens, head width 64; 59.6 M
// MACs in the two products) per kernel set and thread count, with GFLOP/s and
// % of the FMA peak measured at start (fma_peak.h):
//   attention/fused/<isa>         the Attention op's kernel (flash, or the
//                                 reference for scalar), as a session runs it
//   attention/fused_token_major/<isa>
//                                 the same op on token-major operands
//                                 ([197, 12, 64], token_major = 1), as the
//                                 importer leaves vit_b16 without the head
//                                 split's Transposes
//   attention/fused_int8_qk/<isa> the same op with INT8 scores (q_scale,
//                                 q_zero_point, k_scale, as calibrate writes):
//                                 Q·Kᵀ on the INT8 GEMM, softmax and P·V FP32
//   attention/unfused_ops/<isa>   MatMul(Q, Kᵀ) -> Softmax -> MatMul(P, V) through
//                                 the same OpDefs a graph without the fusion runs
//   attention/unfused_sgemm/<isa> the packed SGEMM per head for both products
//                                 plus the Softmax op's kernel: the best
//                                 unfused path our kernels give
// FLOPs are counted as 2 · MACs of the two products for every variant.
#include <benchmark/benchmark.h>

#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "common/sgemm.h"
#include "bench_main.h"
#include "fma_peak.h"
#include "platform/cpu_features.h"
#include "ops/op_def.h"
#include "thread_pool.h"

namespace synet::bench {
namespace {

FmaPeak g_peak;

constexpr int64_t kHeads = 12, kSeq = 197, kDim = 64;
constexpr double kFlops = 2.0 * 2.0 * kHeads * kSeq * kSeq * kDim;


std::vector<float> randv(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

// One node with its kernel, created the way Session::create does.
class OpRunner {
 public:
  OpRunner(OpType op, std::vector<Shape> in_shapes, const KernelConfig& cfg, std::vector<Attribute> attrs = {}) {
    node_.op = op;
    node_.name = op_type_name(op);
    node_.attrs = std::move(attrs);
    for (size_t i = 0; i < in_shapes.size(); ++i) {
      auto t = std::make_unique<TensorInfo>();
      t->name = "in" + std::to_string(i);
      t->dtype = DType::kFloat32;
      t->shape = in_shapes[i];
      t->kind = TensorKind::kInput;
      ins_.push_back(std::move(t));
    }
    out_.name = "out";
    std::vector<const TensorInfo*> ins;
    for (auto& t : ins_) ins.push_back(t.get());
    TensorInfo* outs[] = {&out_};
    node_.inputs.assign(ins.size(), 0);
    node_.outputs.assign(1, 0);
    const NodeView v{node_, ins, outs};
    const OpDef* def = find_op_def(op);
    ok_ = def != nullptr && def->infer(v).ok();
    if (!ok_) return;
    auto k = def->create(v, cfg);
    ok_ = k.ok();
    if (!ok_) return;
    kernel_ = std::move(*k);
    scratch_ = AlignedFloats(kernel_->scratch_bytes() / sizeof(float) + 16);
  }
  bool ok() const { return ok_; }
  const Shape& out_shape() const { return out_.shape; }
  const char* name() const { return kernel_->name(); }

  void run(std::vector<const float*> in, float* out, ThreadPool* pool) {
    std::vector<TensorRef> in_refs;
    for (size_t i = 0; i < in.size(); ++i)
      in_refs.push_back(TensorRef{DType::kFloat32, ins_[i]->shape, const_cast<float*>(in[i])});
    const TensorRef out_ref{DType::kFloat32, out_.shape, out};
    KernelArgs a;
    a.inputs = in_refs;
    a.outputs = std::span<const TensorRef>(&out_ref, 1);
    a.scratch = scratch_.data();
    a.pool = pool;
    benchmark::DoNotOptimize(kernel_->run(a));
  }

 private:
  Node node_;
  std::vector<std::unique_ptr<TensorInfo>> ins_;
  TensorInfo out_;
  std::unique_ptr<Kernel> kernel_;
  AlignedFloats scratch_;
  bool ok_ = false;
};

KernelConfig config(IsaLevel isa, int threads) {
  KernelConfig c;
  c.isa = isa;
  c.num_threads = threads;
  c.cpu = &cpu_features();
  return c;
}

Attribute float_attr(const char* name, float v) {
  Attribute a;
  a.name = name;
  a.type = AttrType::kFloat;
  a.f = v;
  return a;
}
Attribute int_attr(const char* name, int64_t v) {
  Attribute a;
  a.name = name;
  a.type = AttrType::kInt;
  a.i = v;
  return a;
}

void report(benchmark::State& state, double seconds, int threads, const std::string& label) {
  const double gflops = kFlops * static_cast<double>(state.iterations()) / seconds * 1e-9;
  state.counters["GFLOPs"] = gflops;
  state.counters["pct_peak"] = gflops / peak_gflops(g_peak, threads) * 100.0;
  state.SetLabel(label);
}

template <class F>
double time_loop(benchmark::State& state, F&& f) {
  double seconds = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    f();
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    benchmark::ClobberMemory();
  }
  return seconds;
}

const auto g_q = randv(kHeads * kSeq * kDim, 1);
const auto g_k = randv(kHeads * kSeq * kDim, 2);
const auto g_v = randv(kHeads * kSeq * kDim, 3);

void BM_Fused(benchmark::State& state, IsaLevel isa, bool int8_scores, bool token_major) {
  const int threads = static_cast<int>(state.range(0));
  std::vector<Attribute> attrs = {float_attr("scale", 0.125f)};
  if (token_major) attrs.push_back(int_attr("token_major", 1));
  const Shape shape = token_major ? Shape{kSeq, kHeads, kDim} : Shape{kHeads, kSeq, kDim};
  if (int8_scores)  // the operands lie in [-1, 1]
    attrs.insert(attrs.end(), {float_attr("q_scale", 2.f / 255.f), int_attr("q_zero_point", 128),
                               float_attr("k_scale", 1.f / 127.f)});
  OpRunner att(OpType::kAttention, {shape, shape, shape}, config(isa, threads), attrs);
  if (!att.ok()) {
    state.SkipWithError("Attention op did not build");
    return;
  }
  std::vector<float> y(static_cast<size_t>(kHeads * kSeq * kDim));
  ThreadPool pool(threads);
  const double s = time_loop(state, [&] { att.run({g_q.data(), g_k.data(), g_v.data()}, y.data(), &pool); });
  report(state, s, threads, att.name());
}

void BM_UnfusedOps(benchmark::State& state, IsaLevel isa) {
  const int threads = static_cast<int>(state.range(0));
  const KernelConfig cfg = config(isa, threads);
  // Kᵀ as the exported graph feeds it ([H, D, S], from a Transpose; not timed).
  std::vector<float> kt(g_k.size());
  for (int64_t h = 0; h < kHeads; ++h)
    for (int64_t j = 0; j < kSeq; ++j)
      for (int64_t d = 0; d < kDim; ++d)
        kt[static_cast<size_t>((h * kDim + d) * kSeq + j)] = g_k[static_cast<size_t>((h * kSeq + j) * kDim + d)];
  OpRunner qk(OpType::kMatMul, {Shape{kHeads, kSeq, kDim}, Shape{kHeads, kDim, kSeq}}, cfg);
  OpRunner sm(OpType::kSoftmax, {Shape{kHeads, kSeq, kSeq}}, cfg, {int_attr("axis", -1)});
  OpRunner pv(OpType::kMatMul, {Shape{kHeads, kSeq, kSeq}, Shape{kHeads, kSeq, kDim}}, cfg);
  if (!qk.ok() || !sm.ok() || !pv.ok()) {
    state.SkipWithError("ops did not build");
    return;
  }
  std::vector<float> s(static_cast<size_t>(kHeads * kSeq * kSeq)), p(s.size()), y(g_q.size());
  ThreadPool pool(threads);
  const double sec = time_loop(state, [&] {
    qk.run({g_q.data(), kt.data()}, s.data(), &pool);
    sm.run({s.data()}, p.data(), &pool);
    pv.run({p.data(), g_v.data()}, y.data(), &pool);
  });
  report(state, sec, threads, std::string(qk.name()) + " + " + sm.name() + " + " + pv.name());
}

void BM_UnfusedSgemm(benchmark::State& state, IsaLevel isa) {
  const int threads = static_cast<int>(state.range(0));
  const SgemmPlan qk = sgemm_plan(isa, &cpu_features(), kSeq, kSeq, kDim, threads);
  const SgemmPlan pv = sgemm_plan(isa, &cpu_features(), kSeq, kDim, kSeq, threads);
  AlignedFloats scratch(std::max(qk.scratch_bytes(), pv.scratch_bytes()) / sizeof(float) + 16);
  OpRunner sm(OpType::kSoftmax, {Shape{kHeads, kSeq, kSeq}}, config(isa, threads), {int_attr("axis", -1)});
  if (!sm.ok()) {
    state.SkipWithError("Softmax op did not build");
    return;
  }
  std::vector<float> s(static_cast<size_t>(kHeads * kSeq * kSeq)), p(s.size()), y(g_q.size());
  ThreadPool pool(threads);
  const double sec = time_loop(state, [&] {
    for (int64_t h = 0; h < kHeads; ++h) {
      // K read transposed in place: element (d, j) of Kᵀ at k[j * D + d].
      const SgemmOperand a{g_q.data() + h * kSeq * kDim, kDim, false, false};
      const SgemmOperand b{g_k.data() + h * kSeq * kDim, kDim, true, false};
      sgemm_run(qk, a, b, s.data() + h * kSeq * kSeq, kSeq, {}, scratch.data(), &pool);
    }
    sm.run({s.data()}, p.data(), &pool);
    for (int64_t h = 0; h < kHeads; ++h) {
      const SgemmOperand a{p.data() + h * kSeq * kSeq, kSeq, false, false};
      const SgemmOperand b{g_v.data() + h * kSeq * kDim, kDim, false, false};
      sgemm_run(pv, a, b, y.data() + h * kSeq * kDim, kDim, {}, scratch.data(), &pool);
    }
  });
  report(state, sec, threads, std::string(qk.uk.name) + " + " + sm.name());
}


void register_all() {
  const IsaLevel isas[] = {IsaLevel::kAvx512, IsaLevel::kAvx2, IsaLevel::kNeon, IsaLevel::kScalar};
  for (IsaLevel isa : isas) {
    if (!isa_supported(isa, cpu_features())) continue;
    const std::string suffix = std::string("/") + isa_name(isa);
    benchmark::RegisterBenchmark(("attention/fused" + suffix).c_str(), BM_Fused, isa, false, false)
        ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("attention/fused_token_major" + suffix).c_str(), BM_Fused, isa, false, true)
        ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("attention/fused_int8_qk" + suffix).c_str(), BM_Fused, isa, true, false)
        ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
    benchmark::RegisterBenchmark(("attention/unfused_ops" + suffix).c_str(), BM_UnfusedOps, isa)
        ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
    if (isa != IsaLevel::kScalar)
      benchmark::RegisterBenchmark(("attention/unfused_sgemm" + suffix).c_str(), BM_UnfusedSgemm, isa)
          ->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);
  }
}

}  // namespace
}  // namespace synet::bench

namespace synet::bench {
namespace {
void print_problem() {
  std::printf("one ViT-B attention: %lld heads x %lld tokens x d %lld, %.1f MFLOP\n", static_cast<long long>(kHeads),
              static_cast<long long>(kSeq), static_cast<long long>(kDim), kFlops * 1e-6);
}
}  // namespace
}  // namespace synet::bench

int main(int argc, char** argv) {
  return synet::bench::run_benchmarks(argc, argv, &synet::bench::g_peak, synet::bench::register_all,
                                      synet::bench::print_problem);
}
