#include "bench_compare.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include "bench_inputs.h"
#include "bench_opencv.h"
#include "bench_ort.h"

namespace synet::cli {

namespace {

double now_ms() {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Removes the temporary input files for the ORT process however we leave.
struct TempDir {
  std::string path;
  ~TempDir() {
    if (path.empty()) return;
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

const FrameworkResult* find(const std::vector<FrameworkResult>& r, const std::string& name) {
  for (const auto& x : r)
    if (x.name == name && x.ok) return &x;
  return nullptr;
}

}  // namespace

bool run_compare(Session& session, const Model& model, const CompareOptions& options,
                 std::vector<FrameworkResult>* results, std::string* error) {
  results->assign(options.baseline != nullptr ? 4 : 3, {});
  FrameworkResult& syn = (*results)[0];
  FrameworkResult& ocv = (*results)[1];
  FrameworkResult& ort = (*results)[2];
  FrameworkResult* base = options.baseline != nullptr ? &(*results)[3] : nullptr;
  if (base != nullptr) {
    base->name = "synet baseline";
    base->version = options.baseline_label;
    base->ok = true;
  }
  syn.name = "synet";
  syn.ok = true;
  ocv.name = "OpenCV DNN";
  ocv.version = OpenCvRunner::version();
  ort.name = "ONNX Runtime";

  std::vector<InputData> inputs;
  for (const auto& in : model.inputs()) {
    auto view = session.input(in.name);
    if (!view.ok()) {
      *error = view.status().to_string();
      return false;
    }
    inputs.push_back({in.name, *view});
  }
  std::unique_ptr<OpenCvRunner> cv;
  if (options.with_opencv)
    cv = OpenCvRunner::create(options.onnx_path, options.threads, inputs, &ocv.error);
  else
    ocv.error = "left out (--without opencv)";
  if (cv) {
    ocv.ok = true;
    for (long long i = 0; i < options.warmup && ocv.ok; ++i) ocv.ok = cv->run(&ocv.error);
  }

  TempDir tmp;
  std::unique_ptr<OrtProcess> orp;
  if (!options.with_ort) {
    ort.error = "left out (--without ort)";
  } else {
    std::string dir = (std::filesystem::temp_directory_path() / "synet-bench-XXXXXX").string();
    if (::mkdtemp(dir.data()) == nullptr) {
      ort.error = "cannot create a temporary directory for its inputs";
    } else {
      tmp.path = dir;
      OrtOptions oo;
      oo.node = options.node;
      oo.script = options.ort_script;
      oo.model = options.onnx_path;
      oo.threads = options.threads;
      oo.warmup = options.warmup;
      if (save_inputs(session, model, dir, &oo.inputs, &ort.error)) orp = OrtProcess::start(oo, &ort.error);
    }
  }
  if (orp) {
    ort.ok = true;
    ort.version = orp->version();
  }

  auto settle = [&] {
    if (options.settle_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(options.settle_ms));
  };
  // k timed runs of a synet session; false (and *error) when one fails.
  auto synet_block = [&](Session& s, int k, std::vector<double>* ms) {
    for (int i = 0; i < k; ++i) {
      double t0 = now_ms();
      Status st = s.run();
      double t1 = now_ms();
      if (!st.ok()) {
        *error = st.to_string();
        return false;
      }
      ms->push_back(t1 - t0);
    }
    return true;
  };
  for (long long done = 0; done < options.runs;) {
    const int k = static_cast<int>(std::min<long long>(options.block, options.runs - done));
    settle();
    if (!synet_block(session, k, &syn.ms)) return false;
    if (base != nullptr) {
      settle();
      if (!synet_block(*options.baseline, k, &base->ms)) {
        *error = "the baseline model: " + *error;
        return false;
      }
    }
    if (ocv.ok) settle();
    for (int i = 0; i < k && ocv.ok; ++i) {
      double t0 = now_ms();
      ocv.ok = cv->run(&ocv.error);
      ocv.ms.push_back(now_ms() - t0);
    }
    if (ort.ok) {
      settle();
      ort.ok = orp->run_block(k, &ort.ms, &ort.error);
    }
    done += k;
  }
  for (auto& r : *results) {
    if (!r.ok) r.ms.clear();  // a framework that stopped midway has no comparable distribution
    r.stats = compute_stats(r.ms);
    r.block = options.block;
  }
  return true;
}

void print_compare(const std::vector<FrameworkResult>& results, std::FILE* f) {
  std::fprintf(f, "\ncomparison (interleaved blocks, same inputs, same thread count)\n");
  std::fprintf(f, "  %-14s %-10s %10s %10s %10s %10s   %s\n", "framework", "version", "p50 ms", "p90 ms", "p99 ms",
               "mean ms", "synet/this (p50)");
  const FrameworkResult* syn = find(results, "synet");
  for (const auto& r : results) {
    if (!r.ok) {
      std::fprintf(f, "  %-14s %s\n", (r.name + ":").c_str(), r.error.c_str());
      continue;
    }
    std::string ratio = "";
    if (syn != nullptr && &r != syn && r.stats.p50_ms > 0) {
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.2f", syn->stats.p50_ms / r.stats.p50_ms);
      ratio = buf;
    }
    std::fprintf(f, "  %-14s %-10s %10.3f %10.3f %10.3f %10.3f   %s\n", r.name.c_str(),
                 r.version.empty() ? "-" : r.version.c_str(),
                 r.stats.p50_ms, r.stats.p90_ms, r.stats.p99_ms, r.stats.mean_ms, ratio.c_str());
  }
  const FrameworkResult* ort = find(results, "ONNX Runtime");
  const FrameworkResult* ocv = find(results, "OpenCV DNN");
  const FrameworkResult* base = find(results, "synet baseline");
  if (syn != nullptr) {
    for (const auto* other : {ort, ocv, base}) {
      if (other == nullptr) continue;
      std::fprintf(f, "  synet / %-12s p50 %.2f  p90 %.2f  p99 %.2f\n", other->name.c_str(),
                   syn->stats.p50_ms / other->stats.p50_ms, syn->stats.p90_ms / other->stats.p90_ms,
                   syn->stats.p99_ms / other->stats.p99_ms);
      const BlockRatios br = block_ratios(syn->ms, other->ms, syn->block);
      if (br.count > 0)
        std::fprintf(f, "  %-21s block p50s paired: median %.2f, range %.2f-%.2f over %zu blocks\n", "", br.median,
                     br.min, br.max, br.count);
    }
  }
}

std::string compare_json(const std::vector<FrameworkResult>& results) {
  std::string s = "{\"frameworks\":[";
  for (size_t i = 0; i < results.size(); ++i) {
    const auto& r = results[i];
    s += i ? "," : "";
    s += "{\"name\":" + json_string(r.name) + ",\"version\":" + json_string(r.version) +
         ",\"ok\":" + (r.ok ? "true" : "false");
    if (r.ok)
      s += ",\"latency\":" + stats_json(r.stats);
    else
      s += ",\"error\":" + json_string(r.error);
    s += "}";
  }
  s += "],\"ratios\":{";
  const FrameworkResult* syn = find(results, "synet");
  bool first = true;
  const std::pair<const char*, const char*> others[] = {
      {"ONNX Runtime", "ort"}, {"OpenCV DNN", "opencv"}, {"synet baseline", "baseline"}};
  for (const auto& [other_name, key] : others) {
    const FrameworkResult* other = find(results, other_name);
    if (syn == nullptr || other == nullptr) continue;
    s += first ? "" : ",";
    first = false;
    s += json_string(std::string("synet/") + key) +
         ":{\"p50\":" + json_number(syn->stats.p50_ms / other->stats.p50_ms) +
         ",\"p90\":" + json_number(syn->stats.p90_ms / other->stats.p90_ms) +
         ",\"p99\":" + json_number(syn->stats.p99_ms / other->stats.p99_ms);
    const BlockRatios br = block_ratios(syn->ms, other->ms, syn->block);
    s += ",\"blocks\":{\"count\":" + std::to_string(br.count) + ",\"median\":" + json_number(br.median) +
         ",\"min\":" + json_number(br.min) + ",\"max\":" + json_number(br.max) + "}}";
  }
  return s + "}}";
}

}  // namespace synet::cli
