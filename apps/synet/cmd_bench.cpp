// Latency distribution of repeated runs. The FP32-kernel issue extends this
// with --profile and --compare; this is the core measurement loop.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>

#include "cli.h"
#include "commands.h"
#include "model_source.h"

namespace synet::cli {

namespace {

// Inputs get deterministic pseudo-random values in [0, 1) (floats) or 0.
void fill_inputs(Session& session, const Model& model) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<float> dist(0.f, 1.f);
  for (const auto& in : model.inputs()) {
    auto view = session.input(in.name);
    if (!view.ok()) continue;
    if (view->dtype == DType::kFloat32) {
      float* p = view->data<float>();
      for (int64_t i = 0; i < view->numel(); ++i) p[i] = dist(rng);
    } else {
      std::memset(view->ptr, 0, view->nbytes());
    }
  }
}

double percentile(const std::vector<double>& sorted, double p) {
  if (sorted.empty()) return 0;
  double idx = p / 100.0 * static_cast<double>(sorted.size() - 1);
  auto lo = static_cast<size_t>(std::floor(idx));
  size_t hi = std::min(sorted.size() - 1, lo + 1);
  double frac = idx - static_cast<double>(lo);
  return sorted[lo] * (1 - frac) + sorted[hi] * frac;
}

}  // namespace

int cmd_bench(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--runs", "-n", true, false, "timed runs (default 20)"},
      {"--warmup", "", true, false, "untimed runs first (default 3)"},
      {"--threads", "-t", true, false, "worker threads (default 1)"},
      {"--shape", "", true, true, "NAME:1x3x240x320 for an .onnx model with symbolic input dims"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet bench: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet bench MODEL(.synet|.onnx) [--runs N] [--threads T]\n\n"
                "Warm-up, then N timed runs on fixed pseudo-random inputs: min/p50/p90/p99/max, mean +- sd,\n"
                "FPS, arena bytes, weight bytes, peak RSS.\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1) {
    std::fprintf(stderr, "synet bench: need exactly one model file (see --help)\n");
    return 2;
  }
  long long runs = 20, warmup = 3, threads = 1;
  if ((args.has("--runs") && !parse_int(args.get("--runs"), 1, 1000000, &runs)) ||
      (args.has("--warmup") && !parse_int(args.get("--warmup"), 0, 1000000, &warmup)) ||
      (args.has("--threads") && !parse_int(args.get("--threads"), 1, 256, &threads))) {
    std::fprintf(stderr, "synet bench: --runs, --warmup and --threads take positive integers\n");
    return 2;
  }
  auto model = load_model_any(args.positional[0], args.all("--shape"));
  if (!model.ok()) {
    std::fprintf(stderr, "synet bench: %s\n", model.status().to_string().c_str());
    return 1;
  }
  SessionOptions opt;
  opt.num_threads = static_cast<int>(threads);
  auto session = Session::create(*model, opt);
  if (!session.ok()) {
    std::fprintf(stderr, "synet bench: %s\n", session.status().to_string().c_str());
    return 1;
  }
  fill_inputs(**session, **model);
  for (long long i = 0; i < warmup; ++i) {
    if (Status st = (*session)->run(); !st.ok()) {
      std::fprintf(stderr, "synet bench: %s\n", st.to_string().c_str());
      return 1;
    }
  }
  std::vector<double> ms;
  ms.reserve(static_cast<size_t>(runs));
  for (long long i = 0; i < runs; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    Status st = (*session)->run();
    auto t1 = std::chrono::steady_clock::now();
    if (!st.ok()) {
      std::fprintf(stderr, "synet bench: %s\n", st.to_string().c_str());
      return 1;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
  }
  double mean = 0;
  for (double v : ms) mean += v;
  mean /= static_cast<double>(ms.size());
  double var = 0;
  for (double v : ms) var += (v - mean) * (v - mean);
  double sd = ms.size() > 1 ? std::sqrt(var / static_cast<double>(ms.size() - 1)) : 0.0;
  std::sort(ms.begin(), ms.end());
  struct rusage ru {};
  getrusage(RUSAGE_SELF, &ru);
  std::printf("model      %s\n", args.positional[0].c_str());
  std::printf("threads    %lld, runs %lld (+%lld warm-up), kernels: reference\n", threads, runs, warmup);
  std::printf("latency ms min %.3f  p50 %.3f  p90 %.3f  p99 %.3f  max %.3f\n", ms.front(), percentile(ms, 50),
              percentile(ms, 90), percentile(ms, 99), ms.back());
  std::printf("mean ms    %.3f +- %.3f   FPS %.2f\n", mean, sd, 1000.0 / mean);
  std::printf("arena      %zu bytes, weights %zu bytes, peak RSS %ld kB\n", (*session)->arena_plan().arena_bytes,
              (*model)->weight_bytes(), ru.ru_maxrss);
  return 0;
}

}  // namespace synet::cli
