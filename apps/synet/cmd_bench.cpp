// `synet bench`: latency distribution of repeated runs, optionally with a
// per-op profile (--profile), a Chrome trace (--trace), machine-readable
// output (--json) and a comparison against OpenCV DNN and ONNX Runtime
// (--compare). The pieces live in bench_*.cpp; this file is the flow.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bench_compare.h"
#include "bench_floor.h"
#include "bench_inputs.h"
#include "bench_profile.h"
#include "bench_stats.h"
#include "bench_trace.h"
#include "cli.h"
#include "plots.h"
#include "commands.h"
#include "model_source.h"

namespace synet::cli {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// With a floor loop, each model run is followed by one run of the loop, so
// both see the same minutes of the machine. Each waits out the other's pool
// spin first (FloorLoop::settle), so neither competes with idle spinners.
bool timed_runs(Session& session, long long runs, std::vector<double>* ms, std::string* error,
                FloorLoop* floor = nullptr, std::vector<double>* floor_ms = nullptr) {
  ms->reserve(static_cast<size_t>(runs));
  if (floor != nullptr) floor_ms->reserve(static_cast<size_t>(runs));
  for (long long i = 0; i < runs; ++i) {
    if (floor != nullptr) FloorLoop::settle();
    auto t0 = std::chrono::steady_clock::now();
    Status st = session.run();
    auto t1 = std::chrono::steady_clock::now();
    if (!st.ok()) {
      *error = st.to_string();
      return false;
    }
    ms->push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    if (floor != nullptr) {
      FloorLoop::settle();
      floor_ms->push_back(floor->run_ms());
    }
  }
  return true;
}

// The model's latency the floor loop is sized to: the median of three runs
// after the warm-up.
bool model_latency_ms(Session& session, double* out, std::string* error) {
  std::vector<double> ms;
  if (!timed_runs(session, 3, &ms, error)) return false;
  std::sort(ms.begin(), ms.end());
  *out = ms[1];
  return true;
}

// Profiled runs come after the timed ones so that the clock reads around
// every node never touch the reported latencies. Returns node times per run
// and the index of the run with the median total (the one traced).
bool profiled_runs(Session& session, long long runs, std::vector<std::vector<int64_t>>* times, size_t* median_run,
                   std::string* error) {
  session.set_profiling(true);
  std::vector<std::pair<int64_t, size_t>> totals;
  for (long long r = 0; r < runs; ++r) {
    if (Status st = session.run(); !st.ok()) {
      session.set_profiling(false);
      *error = st.to_string();
      return false;
    }
    auto t = session.node_times_ns();
    times->emplace_back(t.begin(), t.end());
    int64_t total = 0;
    for (int64_t v : t) total += v;
    totals.emplace_back(total, static_cast<size_t>(r));
  }
  session.set_profiling(false);
  std::sort(totals.begin(), totals.end());
  *median_run = totals[totals.size() / 2].second;
  return true;
}

// The --baseline session: the same options, inputs copied from the main
// session (names, dtypes and shapes must match, or the two would not time
// the same work), warmed up as the main one was.
bool open_baseline(const std::string& path, const std::vector<std::string>& shapes, const SessionOptions& opt,
                   const Session& main, const Model& main_model, long long warmup, std::shared_ptr<const Model>* model,
                   std::unique_ptr<Session>* session, std::string* error) {
  auto m = load_model_any(path, shapes);
  if (!m.ok()) {
    *error = m.status().to_string();
    return false;
  }
  auto s = Session::create(*m, opt);
  if (!s.ok()) {
    *error = s.status().to_string();
    return false;
  }
  if ((*m)->inputs().size() != main_model.inputs().size()) {
    *error = "it has " + std::to_string((*m)->inputs().size()) + " inputs, MODEL has " +
             std::to_string(main_model.inputs().size());
    return false;
  }
  for (const auto& in : main_model.inputs()) {
    auto src = main.input(in.name);
    auto dst = (*s)->input(in.name);
    if (!src.ok() || !dst.ok()) {
      *error = "it has no input '" + in.name + "'";
      return false;
    }
    if (dst->dtype != src->dtype || !(dst->shape == src->shape)) {
      *error = "its input '" + in.name + "' is " + dtype_name(dst->dtype) + " " + dst->shape.to_string() +
               ", MODEL's is " + dtype_name(src->dtype) + " " + src->shape.to_string();
      return false;
    }
    std::memcpy(dst->ptr, src->ptr, src->nbytes());
  }
  for (long long i = 0; i < warmup; ++i) {
    if (Status st = (*s)->run(); !st.ok()) {
      *error = st.to_string();
      return false;
    }
  }
  *model = *m;
  *session = std::move(*s);
  return true;
}

double spread(const LatencyStats& s) { return s.p50_ms > 0 ? s.p99_ms / s.p50_ms : 0; }

std::string floor_json(const FloorLoop& f, const LatencyStats& fs, const LatencyStats& model) {
  return "{\"loop\":\"fma_" + std::string(f.isa()) + "\",\"threads\":" + std::to_string(f.threads()) +
         ",\"iters\":" + std::to_string(f.iters()) + ",\"latency\":" + stats_json(fs) +
         ",\"p99_over_p50\":" + json_number(spread(fs)) + ",\"synet_p99_over_p50\":" + json_number(spread(model)) +
         "}";
}

void print_floor(const FloorLoop& f, const LatencyStats& fs, const LatencyStats& model) {
  std::printf("\nfloor      register-only FMA loop (%s, %d threads), one run after each timed run\n", f.isa(),
              f.threads());
  std::printf("floor ms   min %.3f  p50 %.3f  p90 %.3f  p99 %.3f  max %.3f\n", fs.min_ms, fs.p50_ms, fs.p90_ms,
              fs.p99_ms, fs.max_ms);
  std::printf("p99 / p50  synet %.3f, floor %.3f (constant work on this machine)\n", spread(model), spread(fs));
}

}  // namespace

int cmd_bench(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--runs", "-n", true, false, "timed runs (default 20)"},
      {"--warmup", "", true, false, "untimed runs first (default 3)"},
      {"--threads", "-t", true, false, "worker threads (default 1); also OpenCV's and ORT's with --compare"},
      {"--shape", "", true, true, "NAME:1x3x240x320 for an .onnx model with symbolic input dims"},
      {"--isa", "", true, false, "kernel set: scalar|avx2|avx512|neon (default: the best here, or $SYNET_ISA)"},
      {"--input", "-i", true, true, "NAME=FILE.npy input data (default: fixed pseudo-random values)"},
      {"--json", "", false, false, "print one JSON object with every number instead of text"},
      {"--profile", "", false, false, "per-op table (time, share, MACs, GFLOP/s) and per-op-type totals"},
      {"--plot", "", true, false, "FILE.png: histogram of the timed runs' latency"},
      {"--profile-runs", "", true, false, "profiled runs averaged by --profile (default 10)"},
      {"--trace", "", true, false, "FILE.json: Chrome trace (chrome://tracing, Perfetto) of a profiled run"},
      {"--compare", "", false, false, "also time OpenCV DNN and ONNX Runtime on the same ONNX model"},
      {"--floor", "", false, false,
       "after every timed run, time a register-only FMA loop of the same length on the same threads: the "
       "machine's own p99/p50 for constant work"},
      {"--onnx", "", true, false, "the ONNX model for --compare when MODEL is a .synet file"},
      {"--baseline", "", true, false,
       "with --compare: a second model (.synet|.onnx, same inputs) timed in the same rotation, e.g. the FP32 "
       "file next to an INT8 one; prints synet / baseline"},
      {"--without", "", true, true,
       "with --compare: leave out opencv or ort (OpenCV DNN runs in this process and can slow synet's blocks)"},
      {"--block", "", true, false, "runs per framework per round with --compare (default 5)"},
      {"--settle", "", true, false, "idle ms before each framework's block with --compare (default 20; 0: none)"},
      {"--node", "", true, false, "node executable for the ONNX Runtime script (default: node on PATH)"},
      {"--ort-script", "", true, false, "path of bench/ort/ort_bench.mjs (default: found near the binary)"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet bench: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet bench MODEL(.synet|.onnx) [--runs N] [--threads T] [--profile] [--compare] [--json]\n\n"
                "Warm-up, then N timed runs: min/p50/p90/p99/max, mean +- sd, FPS, arena bytes, weight bytes,\n"
                "peak RSS. --compare runs OpenCV DNN (in process) and ONNX Runtime (node, bench/ort; install with\n"
                "scripts/install_bench_deps.sh) on the same inputs, in interleaved blocks, and prints the ratios.\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1) {
    std::fprintf(stderr, "synet bench: need exactly one model file (see --help)\n");
    return 2;
  }
  long long runs = 20, warmup = 3, threads = 1, profile_runs = 10, block = 5, settle_ms = 20;
  if ((args.has("--runs") && !parse_int(args.get("--runs"), 1, 1000000, &runs)) ||
      (args.has("--warmup") && !parse_int(args.get("--warmup"), 0, 1000000, &warmup)) ||
      (args.has("--threads") && !parse_int(args.get("--threads"), 1, 256, &threads)) ||
      (args.has("--profile-runs") && !parse_int(args.get("--profile-runs"), 1, 1000000, &profile_runs)) ||
      (args.has("--block") && !parse_int(args.get("--block"), 1, 1000000, &block)) ||
      (args.has("--settle") && !parse_int(args.get("--settle"), 0, 10000, &settle_ms))) {
    std::fprintf(stderr,
                 "synet bench: --runs, --warmup, --threads, --profile-runs and --block take positive integers, "
                 "--settle 0 to 10000 (ms)\n");
    return 2;
  }
  const std::string model_path = args.positional[0];
  const bool json = args.has("--json");
  const bool compare = args.has("--compare");
  const bool profile = args.has("--profile") || args.has("--trace");
  std::string onnx_path = args.get("--onnx");
  if (compare && onnx_path.empty()) {
    if (!ends_with(model_path, ".onnx")) {
      std::fprintf(stderr, "synet bench: --compare on a .synet file needs --onnx PATH (the model it came from)\n");
      return 2;
    }
    onnx_path = model_path;
  }

  bool with_opencv = true, with_ort = true;
  for (const std::string& w : args.all("--without")) {
    if (w == "opencv") {
      with_opencv = false;
    } else if (w == "ort") {
      with_ort = false;
    } else {
      std::fprintf(stderr, "synet bench: --without takes opencv or ort, not '%s'\n", w.c_str());
      return 2;
    }
  }
  if (args.has("--without") && !compare) {
    std::fprintf(stderr, "synet bench: --without leaves a framework out of --compare; add --compare\n");
    return 2;
  }
  if (args.has("--floor") && compare) {
    std::fprintf(stderr, "synet bench: --floor is timed beside synet's own runs; run it without --compare\n");
    return 2;
  }
  if (args.has("--baseline") && !compare) {
    std::fprintf(stderr, "synet bench: --baseline is timed inside the --compare rotation; add --compare\n");
    return 2;
  }

  auto model = load_model_any(model_path, args.all("--shape"));
  if (!model.ok()) {
    std::fprintf(stderr, "synet bench: %s\n", model.status().to_string().c_str());
    return 1;
  }
  SessionOptions opt;
  opt.num_threads = static_cast<int>(threads);
  opt.isa = args.get("--isa");
  auto session_or = Session::create(*model, opt);
  if (!session_or.ok()) {
    std::fprintf(stderr, "synet bench: %s\n", session_or.status().to_string().c_str());
    return 1;
  }
  Session& session = **session_or;
  if (!fill_inputs(session, **model, args.all("--input"), &err)) {
    std::fprintf(stderr, "synet bench: %s\n", err.c_str());
    return 2;
  }
  for (long long i = 0; i < warmup; ++i) {
    if (Status st = session.run(); !st.ok()) {
      std::fprintf(stderr, "synet bench: %s\n", st.to_string().c_str());
      return 1;
    }
  }
  // Before the baseline and --compare load other models into this process.
  const long long rss_kb = peak_rss_kb();

  std::shared_ptr<const Model> baseline_model;
  std::unique_ptr<Session> baseline;
  if (args.has("--baseline")) {
    if (!open_baseline(args.get("--baseline"), args.all("--shape"), opt, session, **model, warmup, &baseline_model,
                       &baseline, &err)) {
      std::fprintf(stderr, "synet bench: --baseline %s: %s\n", args.get("--baseline").c_str(), err.c_str());
      return 1;
    }
  }

  std::vector<double> ms;
  std::vector<FrameworkResult> cmp;
  if (compare) {
    CompareOptions co;
    co.onnx_path = onnx_path;
    co.threads = static_cast<int>(threads);
    co.runs = runs;
    co.warmup = warmup;
    co.block = static_cast<int>(block);
    co.settle_ms = static_cast<int>(settle_ms);
    co.with_opencv = with_opencv;
    co.with_ort = with_ort;
    co.node = args.get("--node", "node");
    co.ort_script = args.get("--ort-script");
    co.baseline = baseline.get();
    co.baseline_label = std::filesystem::path(args.get("--baseline")).filename().string();
    if (!run_compare(session, **model, co, &cmp, &err)) {
      std::fprintf(stderr, "synet bench: %s\n", err.c_str());
      return 1;
    }
    ms = cmp[0].ms;
  } else if (!args.has("--floor") && !timed_runs(session, runs, &ms, &err)) {
    std::fprintf(stderr, "synet bench: %s\n", err.c_str());
    return 1;
  }
  std::unique_ptr<FloorLoop> floor;
  std::vector<double> floor_ms;
  if (args.has("--floor")) {
    double model_ms = 0;
    bool ok = model_latency_ms(session, &model_ms, &err);
    if (ok) {
      floor = std::make_unique<FloorLoop>(session.num_threads());
      floor->calibrate(model_ms);
      ok = timed_runs(session, runs, &ms, &err, floor.get(), &floor_ms);
    }
    if (!ok) {
      std::fprintf(stderr, "synet bench: %s\n", err.c_str());
      return 1;
    }
  }
  const LatencyStats stats = compute_stats(ms);
  const LatencyStats floor_stats = compute_stats(floor_ms);
  if (args.has("--plot")) {
    app::PlotSpec ps;
    ps.title = "synet bench: " + model_path + " (" + std::to_string(ms.size()) + " runs, " +
               std::to_string(session.num_threads()) + " threads, " + session.isa() + ")";
    ps.x_label = "latency (ms)";
    ps.y_label = "runs";
    ps.x_max = 0;  // fit
    const Status st = app::plot_histogram(ps, ms, 40, args.get("--plot"));
    if (!st.ok()) {
      std::fprintf(stderr, "synet bench: %s\n", st.to_string().c_str());
      return 1;
    }
  }

  Profile prof;
  if (profile) {
    std::vector<std::vector<int64_t>> times;
    size_t median_run = 0;
    if (!profiled_runs(session, profile_runs, &times, &median_run, &err)) {
      std::fprintf(stderr, "synet bench: %s\n", err.c_str());
      return 1;
    }
    prof = make_profile((*model)->graph(), times);
    if (args.has("--trace") && !write_chrome_trace(args.get("--trace"), prof.labels, times[median_run], model_path,
                                                   static_cast<int>(threads), &err)) {
      std::fprintf(stderr, "synet bench: %s\n", err.c_str());
      return 1;
    }
  }

  const size_t arena = session.arena_plan().arena_bytes;
  const size_t weights = (*model)->weight_bytes();
  if (json) {
    std::string s = "{\"model\":" + json_string(model_path) + ",\"threads\":" + std::to_string(threads) +
                    ",\"isa\":" + json_string(session.isa()) +
                    ",\"runs\":" + std::to_string(runs) + ",\"warmup\":" + std::to_string(warmup) +
                    ",\"latency\":" + stats_json(stats) + ",\"arena_bytes\":" + std::to_string(arena) +
                    ",\"weight_bytes\":" + std::to_string(weights) + ",\"peak_rss_kb\":" + std::to_string(rss_kb);
    if (profile) s += ",\"profile\":" + profile_json(prof);
    if (args.has("--trace")) s += ",\"trace\":" + json_string(args.get("--trace"));
    if (compare) s += ",\"compare\":" + compare_json(cmp);
    if (floor) s += ",\"floor\":" + floor_json(*floor, floor_stats, stats);
    std::printf("%s}\n", s.c_str());
    return 0;
  }
  std::printf("model      %s\n", model_path.c_str());
  std::printf("threads    %lld, runs %lld (+%lld warm-up), kernels %s%s\n", threads, runs, warmup, session.isa(),
              compare ? ", interleaved with the comparison" : "");
  std::printf("latency ms min %.3f  p50 %.3f  p90 %.3f  p99 %.3f  max %.3f\n", stats.min_ms, stats.p50_ms,
              stats.p90_ms, stats.p99_ms, stats.max_ms);
  std::printf("mean ms    %.3f +- %.3f   FPS %.2f\n", stats.mean_ms, stats.sd_ms, stats.fps);
  std::printf("arena      %zu bytes, weights %zu bytes, peak RSS %lld kB\n", arena, weights, rss_kb);
  if (profile) print_profile(prof, stdout);
  if (args.has("--trace")) std::printf("\ntrace      %s (open in chrome://tracing or ui.perfetto.dev)\n",
                                       args.get("--trace").c_str());
  if (compare) print_compare(cmp, stdout);
  if (floor) print_floor(*floor, floor_stats, stats);
  return 0;
}

}  // namespace synet::cli
