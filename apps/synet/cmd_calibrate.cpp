// `synet calibrate MODEL --images DIR -o MODEL_int8.synet`: offline INT8
// quantization. Images are decoded with OpenCV and prepared with the model's
// own preprocessing block (the one inference uses); a share of them is held
// out to measure what quantization cost. Steps:
//   1. an observation copy of the graph exposes every tensor the quantizer
//      needs a range for (calibration/graph_quantizer.h);
//   2. pass 1 over the calibration images: min/max; pass 2: 2048-bin |x|
//      histograms; the method picks each tensor's range (range_estimator.h);
//   3. the graph is rewritten to QConv islands and written as a deploy file;
//   4. the report: per-tensor activation SQNR on the held-out images (worst
//      first), and the output's cosine and Pearson correlation vs FP32.
#include <algorithm>
#include <chrono>
#include <functional>
#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "calibrate_masks.h"
#include "calibrate_qdq.h"
#include "cli.h"
#include "commands.h"
#include "deploy/deploy_writer.h"
#include "frame_source.h"
#include "graph_quantizer.h"
#include "model_source.h"
#include "preprocess.h"
#include "quant_metrics.h"
#include "range_estimator.h"

namespace synet::cli {

namespace {

// A progress bar on stderr when it is a terminal; one line per stage otherwise (logs, CI).
struct Progress {
  const char* what;
  size_t total;
  void step(size_t done) const {
    if (isatty(STDERR_FILENO) == 0) {
      if (done == total) std::fprintf(stderr, "  %s: %zu images\n", what, total);
      return;
    }
    const int width = 30, filled = total ? static_cast<int>(width * done / total) : width;
    std::fprintf(stderr, "\r  %-22s [%.*s%*s] %zu/%zu", what, filled, "##############################", width - filled, "",
                 done, total);
    if (done == total) std::fprintf(stderr, "\n");
  }
};

// A model and a session over it, with the preprocessing in front.
struct Runner {
  std::shared_ptr<const Model> model;
  std::unique_ptr<Session> session;
  TensorView input;
};

Expected<Runner> make_runner(Graph g, int threads) {
  Runner r;
  SYNET_ASSIGN_OR_RETURN(r.model, Model::from_graph(std::move(g)));
  SessionOptions so;
  so.num_threads = threads;
  SYNET_ASSIGN_OR_RETURN(r.session, Session::create(r.model, so));
  SYNET_ASSIGN_OR_RETURN(r.input, r.session->input(r.model->inputs()[0].name));
  return r;
}

std::span<const float> view_of(const Session& s, const std::string& name) {
  auto v = s.output(name);
  if (!v.ok()) return {};
  return {v->data<float>(), static_cast<size_t>(v->numel())};
}

// The uint8 round trip the runtime will apply to a tensor.
void fake_quantize(std::span<const float> x, const calib::QuantParams& p, std::vector<float>* out) {
  out->resize(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const float q = std::clamp(std::nearbyint(x[i] / p.scale) + static_cast<float>(p.zero_point), 0.f, 255.f);
    (*out)[i] = (q - static_cast<float>(p.zero_point)) * p.scale;
  }
}

}  // namespace

int cmd_calibrate(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--images", "", true, false, "folder of representative images (decoded with OpenCV)"},
      {"--output", "-o", true, false, "the INT8 deploy file to write"},
      {"--method", "", true, false, "minmax | percentile | entropy | mse (default percentile)"},
      {"--percentile", "", true, false, "for --method percentile (default 99.99)"},
      {"--holdout", "", true, false, "images kept out of calibration to measure the cost (default: every 5th)"},
      {"--keep-fp32", "", true, true, "a Conv, MatMul, Gemm or Attention node name to leave in FP32 (repeatable)"},
      {"--target-cosine", "", true, false,
       "keep the most sensitive layers (convolutions, linear layers) in FP32 until the output's held-out cosine vs FP32 "
       "reaches this"},
      {"--masks", "", true, false,
       "ground-truth masks of the held-out images (as synet eval reads them: 1 traversable, 0 not, 255 ignore)"},
      {"--max-maxf-drop", "", true, false,
       "with --masks: keep the most sensitive layers in FP32 until the held-out MaxF is within this of FP32's"},
      {"--trt-cache", "", true, false, "also write the ranges as a TensorRT INT8 calibration cache"},
      {"--qdq-onnx", "", true, false,
       "also write the calibration as a QDQ ONNX model (Q/DQ + int8 weights; ONNX Runtime runs its Convs as "
       "QLinearConv and its linear layers as QGemm / MatMulIntegerToFloat); "
       "MODEL must be .onnx, opset >= 13"},
      {"--int8-attention", "", false, false,
       "also quantize attention's Q·Kᵀ (uint8 Q, int8 K; softmax and P·V stay FP32): costs a little accuracy and, on "
       "the x86 CPUs measured, saves about 1 % of a ViT's run (docs/calibration.md)"},
      {"--threads", "-t", true, false, "inference threads (default 2)"},
      {"--input", "", true, true, "NAME:SHAPE for an .onnx model with symbolic input dims"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet calibrate: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf(
        "usage: synet calibrate MODEL(.onnx|.synet) --images DIR -o MODEL_int8.synet [--method M]\n\n"
        "Quantizes convolutions and linear layers (MatMul / Gemm with constant weights) to INT8 (per-channel\n"
        "int8 weights, uint8 activations) from ranges measured\n"
        "on representative images, writes the INT8 deploy file, and reports what it cost on held-out\n"
        "images: per-tensor SQNR (worst first) and the output's cosine and Pearson correlation vs FP32.\n\n%s",
        format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1 || !args.has("--images") || !args.has("--output")) {
    std::fprintf(stderr, "synet calibrate: need MODEL, --images DIR and -o OUT (see --help)\n");
    return 2;
  }
  const std::string& model_path = args.positional[0];
  if (args.has("--qdq-onnx") && (model_path.size() < 5 || model_path.compare(model_path.size() - 5, 5, ".onnx") != 0)) {
    std::fprintf(stderr, "synet calibrate: --qdq-onnx needs the .onnx model itself (it rewrites that file), not '%s'\n",
                 model_path.c_str());
    return 2;
  }
  auto fail = [](const std::string& what, const Status& st) {
    std::fprintf(stderr, "synet calibrate: %s: %s\n", what.c_str(), st.to_string().c_str());
    return 1;
  };
  auto method = calib::parse_range_method(args.get("--method", "percentile"));
  if (!method.ok()) return fail("--method", method.status());
  const double percentile = std::atof(args.get("--percentile", "99.99").c_str());
  if (!(percentile > 50 && percentile <= 100)) {
    std::fprintf(stderr, "synet calibrate: --percentile must be in (50, 100]\n");
    return 2;
  }
  const int threads = std::max(1, std::atoi(args.get("--threads", "2").c_str()));
  const double target_cosine = std::atof(args.get("--target-cosine", "0").c_str());
  if (args.has("--target-cosine") && !(target_cosine > 0 && target_cosine <= 1)) {
    std::fprintf(stderr, "synet calibrate: --target-cosine must be in (0, 1]\n");
    return 2;
  }
  const double max_maxf_drop = std::atof(args.get("--max-maxf-drop", "0").c_str());
  if (args.has("--max-maxf-drop") && !(max_maxf_drop >= 0 && max_maxf_drop < 1)) {
    std::fprintf(stderr, "synet calibrate: --max-maxf-drop must be in [0, 1)\n");
    return 2;
  }
  if (args.has("--max-maxf-drop") != args.has("--masks")) {
    std::fprintf(stderr, "synet calibrate: --max-maxf-drop and --masks go together (the MaxF needs the masks)\n");
    return 2;
  }
  const std::set<std::string> keep(args.all("--keep-fp32").begin(), args.all("--keep-fp32").end());
  const bool int8_attention = args.has("--int8-attention");

  // Linear layers stay single-output, as QLinear is.
  auto model = load_model_any(args.positional[0], args.all("--input"), /*fuse_linear_layers=*/false);
  if (!model.ok()) return fail("model", model.status());
  const Graph& fp32 = (*model)->graph();
  if (fp32.inputs.size() != 1 || fp32.outputs.empty())
    return fail("model", Unsupported("calibration needs a model with one image input"));
  auto spec = app::preprocess_from_model(**model);
  if (!spec.ok()) return fail("model input", spec.status());

  // Images: unreadable or odd ones are reported and skipped.
  std::vector<cv::Mat> images;
  std::vector<std::string> names;
  for (const std::string& path : app::list_images(args.get("--images"))) {
    cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
    if (img.empty()) {
      std::fprintf(stderr, "synet calibrate: skipping '%s': not a readable image\n", path.c_str());
      continue;
    }
    if (img.cols < 8 || img.rows < 8) {
      std::fprintf(stderr, "synet calibrate: skipping '%s': %dx%d is too small to calibrate with\n", path.c_str(),
                   img.cols, img.rows);
      continue;
    }
    images.push_back(std::move(img));
    names.push_back(path);
  }
  if (images.empty())
    return fail("--images", InvalidArgument("no usable image in '" + args.get("--images") + "'"));
  // Held-out images: every 5th (or --holdout N: the last N); with one image it serves both.
  std::vector<size_t> calib_idx, held_idx;
  const long holdout = args.has("--holdout") ? std::atol(args.get("--holdout").c_str()) : -1;
  for (size_t i = 0; i < images.size(); ++i) {
    const bool held = holdout >= 0 ? i + static_cast<size_t>(holdout) >= images.size() : i % 5 == 4;
    (held ? held_idx : calib_idx).push_back(i);
  }
  if (calib_idx.empty()) calib_idx = held_idx;
  if (held_idx.empty()) {
    held_idx = calib_idx;
    std::fprintf(stderr, "synet calibrate: warning: no held-out image; the report uses the calibration images\n");
  }
  std::fprintf(stderr, "synet calibrate: %zu calibration and %zu held-out images, %s, preprocessing %s\n",
               calib_idx.size(), held_idx.size(), calib::range_method_name(*method), spec->describe().c_str());

  // The held-out images' masks, for the MaxF rule of mixed precision.
  std::optional<HeldOutMasks> masks;
  if (args.has("--masks")) {
    std::vector<std::string> held_paths;
    std::vector<cv::Mat> held_images;
    for (size_t i : held_idx) {
      held_paths.push_back(names[i]);
      held_images.push_back(images[i]);
    }
    auto m = HeldOutMasks::load(args.get("--masks"), held_paths, held_images, *spec,
                                fp32.tensors[static_cast<size_t>(fp32.outputs[0])].shape);
    if (!m.ok()) return fail("--masks", m.status());
    masks.emplace(std::move(*m));
  }

  // 1. The observation graph.
  const std::vector<int32_t> observed = calib::tensors_needing_ranges(fp32, keep, int8_attention);
  if (observed.empty()) return fail("model", Unsupported("no convolution or linear layer that INT8 can run"));
  Graph obs = fp32;
  for (int32_t t : observed)
    if (std::find(obs.outputs.begin(), obs.outputs.end(), t) == obs.outputs.end()) obs.outputs.push_back(t);
  auto runner = make_runner(obs, threads);
  if (!runner.ok()) return fail("observation session", runner.status());
  app::Preprocessor pre(*spec);
  auto run_image = [&](Runner& r, size_t i) -> Status {
    SYNET_RETURN_IF_ERROR(pre.run(images[i], r.input.data<float>()));
    return r.session->run();
  };

  // 2. Statistics, two passes.
  std::vector<calib::TensorHistogram> hist(observed.size());
  for (int pass = 0; pass < 2; ++pass) {
    Progress bar{pass == 0 ? "ranges (pass 1/2)" : "histograms (pass 2/2)", calib_idx.size()};
    for (size_t k = 0; k < calib_idx.size(); ++k) {
      Status st = run_image(*runner, calib_idx[k]);
      if (!st.ok()) return fail(names[calib_idx[k]], st);
      for (size_t j = 0; j < observed.size(); ++j) {
        const std::span<const float> x = view_of(*runner->session, fp32.tensors[static_cast<size_t>(observed[j])].name);
        if (pass == 0) {
          const uint64_t before = hist[j].nonfinite();
          hist[j].observe_range(x);
          if (hist[j].nonfinite() != before) {
            std::string producer = "a graph input";
            for (const Node& n : fp32.nodes)
              if (std::find(n.outputs.begin(), n.outputs.end(), observed[j]) != n.outputs.end()) producer = "node '" + n.name + "'";
            std::fprintf(stderr, "\nsynet calibrate: %llu NaN/Inf values in '%s' (made by %s) on %s\n",
                         static_cast<unsigned long long>(hist[j].nonfinite() - before),
                         fp32.tensors[static_cast<size_t>(observed[j])].name.c_str(), producer.c_str(),
                         names[calib_idx[k]].c_str());
          }
        } else {
          hist[j].observe(x);
        }
      }
      bar.step(k + 1);
    }
    if (pass == 0)
      for (auto& h : hist) h.start_histogram();
  }
  std::map<int32_t, calib::QuantParams> params;
  for (size_t j = 0; j < observed.size(); ++j)
    params[observed[j]] = calib::uint8_params(calib::choose_range(hist[j], *method, percentile));

  // 3. FP32 reference on the held-out images: per-tensor SQNR of the uint8
  // round trip, and the outputs every INT8 candidate is compared with.
  const std::string out_name = fp32.tensors[static_cast<size_t>(fp32.outputs[0])].name;
  std::vector<double> sqnr_sum(observed.size(), 0.0);
  std::vector<std::vector<float>> ref_out(held_idx.size());
  std::vector<float> fq;
  {
    Progress bar{"FP32 reference", held_idx.size()};
    for (size_t k = 0; k < held_idx.size(); ++k) {
      Status st = run_image(*runner, held_idx[k]);
      if (!st.ok()) return fail(names[held_idx[k]], st);
      for (size_t j = 0; j < observed.size(); ++j) {
        const auto x = view_of(*runner->session, fp32.tensors[static_cast<size_t>(observed[j])].name);
        fake_quantize(x, params[observed[j]], &fq);
        sqnr_sum[j] += std::min(calib::sqnr_db(x, fq), 200.0);
      }
      const auto ref = view_of(*runner->session, out_name);
      ref_out[k].assign(ref.begin(), ref.end());
      bar.step(k + 1);
    }
  }
  double fp32_maxf = 0;
  if (masks) {
    auto f = masks->max_f(ref_out);
    if (!f.ok()) return fail("--masks", f.status());
    fp32_maxf = *f;
  }
  struct Eval {
    double cosine = 0, worst = 1, pearson = 0, ms = 0;
    double maxf = 0;  // with --masks
  };
  // An INT8 graph on the held-out images: output agreement and latency.
  auto evaluate = [&](const Graph& g) -> Expected<Eval> {
    SYNET_ASSIGN_OR_RETURN(Runner r, make_runner(g, threads));
    Eval e;
    std::vector<std::vector<float>> outs;  // for the MaxF, with --masks
    for (size_t k = 0; k < held_idx.size(); ++k) {
      SYNET_RETURN_IF_ERROR(run_image(r, held_idx[k]));
      const auto got = view_of(*r.session, out_name);
      if (masks) outs.emplace_back(got.begin(), got.end());
      const double c = calib::cosine_similarity(ref_out[k], got);
      e.cosine += c;
      e.worst = std::min(e.worst, c);
      e.pearson += calib::pearson_correlation(ref_out[k], got);
    }
    // Latency: the best of 5 warm runs of the session alone (no preprocessing).
    for (int i = 0; i < 5; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      SYNET_RETURN_IF_ERROR(r.session->run());
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      e.ms = i == 0 ? ms : std::min(e.ms, ms);
    }
    if (masks) {
      SYNET_ASSIGN_OR_RETURN(e.maxf, masks->max_f(outs));
    }
    e.cosine /= static_cast<double>(held_idx.size());
    e.pearson /= static_cast<double>(held_idx.size());
    return e;
  };
  auto build = [&](const std::set<std::string>& sensitive, calib::QuantizeSummary* sum) {
    calib::QuantizeOptions qo;
    qo.keep_fp32 = keep;
    qo.sensitive = sensitive;
    qo.int8_attention = int8_attention;
    return calib::quantize_graph(fp32, params, qo, sum);
  };

  // 4. The INT8 graph; with --target-cosine, the most sensitive convolutions
  // (each measured quantized alone) go back to FP32 until the target holds.
  calib::QuantizeSummary summary;
  auto int8 = build({}, &summary);
  if (!int8.ok()) return fail("quantize", int8.status());
  auto all_int8 = evaluate(*int8);
  if (!all_int8.ok()) return fail("INT8 session", all_int8.status());
  Eval final_eval = *all_int8;
  std::set<std::string> chosen;  // sent back to FP32 by mixed precision
  // The targets: the score map's cosine and/or, with masks, the MaxF drop.
  // Layers are ranked by the cosine drop each causes alone (MaxF over a few
  // images is too coarse to rank single layers); MaxF decides when to stop.
  auto meets_targets = [&](const Eval& e) {
    return (!args.has("--target-cosine") || e.cosine >= target_cosine) && (!masks || fp32_maxf - e.maxf <= max_maxf_drop);
  };
  if ((args.has("--target-cosine") || masks) && !meets_targets(final_eval)) {
    // Every quantizable layer, convolution or linear, is a candidate.
    const std::vector<std::string> layers = calib::quantizable_nodes(fp32, keep, int8_attention);
    std::vector<std::pair<double, std::string>> drop;
    Progress bar{"sensitivity", layers.size()};
    for (size_t i = 0; i < layers.size(); ++i) {
      std::set<std::string> others(layers.begin(), layers.end());
      others.erase(layers[i]);
      auto g = build(others, nullptr);
      if (!g.ok()) return fail("quantize", g.status());
      auto e = evaluate(*g);
      if (!e.ok()) return fail("sensitivity", e.status());
      drop.emplace_back(1.0 - e->cosine, layers[i]);
      bar.step(i + 1);
    }
    std::sort(drop.begin(), drop.end(), std::greater<>());
    std::printf("sensitivity (cosine drop with only this layer in INT8), worst first:\n");
    for (size_t i = 0; i < drop.size() && i < 10; ++i) std::printf("  %-44.44s %.3e\n", drop[i].second.c_str(), drop[i].first);
    for (const auto& [d, name] : drop) {
      chosen.insert(name);
      auto g = build(chosen, &summary);
      if (!g.ok()) return fail("quantize", g.status());
      auto e = evaluate(*g);
      if (!e.ok()) return fail("INT8 session", e.status());
      int8 = std::move(g);
      final_eval = *e;
      if (meets_targets(final_eval)) break;
    }
    if (masks && !meets_targets(final_eval))
      std::fprintf(stderr, "synet calibrate: warning: MaxF %.4f is %.4f below FP32's %.4f even with every layer in FP32\n",
                   final_eval.maxf, fp32_maxf - final_eval.maxf, fp32_maxf);
    if (args.has("--target-cosine") && final_eval.cosine < target_cosine)
      std::fprintf(stderr, "synet calibrate: warning: cosine %.6f misses the target %.6f even with every layer in FP32\n",
                   final_eval.cosine, target_cosine);
  }
  int8->metadata.emplace_back("quantization.method", calib::range_method_name(*method));
  int8->metadata.emplace_back("quantization.calibration_images", std::to_string(calib_idx.size()));
  Status st = write_deploy_file(*int8, args.get("--output"));
  if (!st.ok()) return fail("write", st);
  QdqRequest qr{.onnx_path = model_path, .out_path = args.get("--qdq-onnx"), .input_shapes = args.all("--input"),
                .fp32 = &fp32, .int8 = &*int8, .ranges = &params, .images = {}, .preprocess = *spec,
                .method = *method, .percentile = percentile, .threads = threads};
  for (size_t i : calib_idx) qr.images.push_back(&images[i]);
  if (args.has("--trt-cache")) {
    Status ts = write_calibration_trt_cache(qr, observed, args.get("--trt-cache"));
    if (!ts.ok()) return fail("--trt-cache", ts);
  }
  if (args.has("--qdq-onnx")) {
    Status qs = write_calibration_qdq(qr);
    if (!qs.ok()) return fail("--qdq-onnx", qs);
  }

  // 5. The report.
  const double nh = static_cast<double>(held_idx.size());
  std::vector<size_t> order(observed.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return sqnr_sum[a] < sqnr_sum[b]; });
  std::printf("wrote %s: %d of %d convolutions in INT8 (%d quantize, %d dequantize nodes)\n",
              args.get("--output").c_str(), summary.quantized, summary.quantized + static_cast<int>(summary.fp32.size()),
              summary.quantize_nodes, summary.dequantize_nodes);
  std::printf("  and %d of %d linear layers (MatMul / Gemm) in INT8\n", summary.quantized_linear,
              summary.quantized_linear + static_cast<int>(summary.fp32_linear.size()));
  const int attention = summary.quantized_attention + static_cast<int>(summary.fp32_attention.size());
  if (attention > 0)
    std::printf("  and %d of %d attention ops with INT8 scores (Q·Kᵀ; softmax and P·V in FP32)\n",
                summary.quantized_attention, attention);
  if (summary.quantized_resize_conv > 0)
    std::printf("  and %d PSP branch convolution(s) (ResizeConv) with an INT8 GEMM\n", summary.quantized_resize_conv);
  for (const std::string& s : summary.fp32) std::printf("  FP32: %s\n", s.c_str());
  for (const std::string& s : summary.fp32_linear) std::printf("  FP32: %s\n", s.c_str());
  for (const std::string& s : summary.fp32_attention) std::printf("  FP32: %s\n", s.c_str());
  std::printf("\nactivation SQNR on %zu held-out images (uint8 round trip; worst first):\n", held_idx.size());
  std::printf("  %-40s %10s %12s %12s %4s\n", "tensor", "SQNR dB", "range lo", "range hi", "zp");
  for (size_t r = 0; r < order.size(); ++r) {
    const size_t j = order[r];
    if (r == 15 && order.size() > 20) {
      std::printf("  ... %zu more\n", order.size() - 15);
      break;
    }
    const calib::QuantParams& p = params[observed[j]];
    std::printf("  %-40.40s %10.2f %12.5g %12.5g %4d\n", fp32.tensors[static_cast<size_t>(observed[j])].name.c_str(),
                sqnr_sum[j] / nh, -p.zero_point * p.scale, (255 - p.zero_point) * p.scale, p.zero_point);
  }
  if (!chosen.empty()) {
    std::string target;
    if (args.has("--target-cosine")) target = "cosine >= " + args.get("--target-cosine");
    if (masks) target += std::string(target.empty() ? "" : " and ") + "MaxF drop <= " + args.get("--max-maxf-drop");
    std::printf("\nmixed precision for %s: all-INT8 cosine %.6f at %.2f ms; with %zu layer(s) back in "
                "FP32: %.2f ms (%+.2f ms)\n",
                target.c_str(), all_int8->cosine, all_int8->ms, chosen.size(), final_eval.ms,
                final_eval.ms - all_int8->ms);
  }
  std::printf("\noutput '%s', INT8 vs FP32 on held-out images: cosine %.6f (worst %.6f), Pearson %.6f\n",
              out_name.c_str(), final_eval.cosine, final_eval.worst, final_eval.pearson);
  if (masks)
    std::printf("MaxF on the %zu held-out masks: FP32 %.4f, INT8 %.4f (drop %.4f; all-INT8 drop %.4f)\n", masks->size(),
                fp32_maxf, final_eval.maxf, fp32_maxf - final_eval.maxf, fp32_maxf - all_int8->maxf);
  return 0;
}

}  // namespace synet::cli
