// `synet eval`: the SyNeT paper's metrics for one or more models on a folder
// of images with ground-truth masks (and optionally inserted-obstacle masks
// for the object-centric FPR), side by side. Mask convention
// (docs/evaluation.md): 8-bit, same base name as the image, 1 = traversable,
// 0 = non-traversable, 255 = ignore; object masks: non-zero = obstacle.
// Scores are upsampled (bilinear) to the mask's resolution before counting.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "bench_stats.h"
#include "cli.h"
#include "commands.h"
#include "frame_source.h"
#include "mask_scoring.h"
#include "model_source.h"
#include "plots.h"
#include "preprocess.h"
#include "score_map.h"
#include "traversability_metrics.h"

namespace synet::cli {

namespace {

namespace fs = std::filesystem;

struct ModelEval {
  std::string path;
  std::shared_ptr<const Model> model;
  std::unique_ptr<Session> session;
  std::unique_ptr<app::Preprocessor> pre;
  std::unique_ptr<app::ScoreMapper> mapper;
  TensorView in, out;
  eval::PixelMetricAccumulator pixels;
  eval::ObjectFprAccumulator objects;
  int images = 0;
};

Status score_image(ModelEval& m, const cv::Mat& img, cv::Mat* scores_full) {
  app::FrameMapping map;
  SYNET_RETURN_IF_ERROR(m.pre->run(img, m.in.data<float>(), &map));
  SYNET_RETURN_IF_ERROR(m.session->run());
  return full_resolution_scores(m.pre->spec(), map, *m.mapper, m.out.data<float>(), img.size(), scores_full);
}

std::string fmt(double v) {
  if (std::isnan(v)) return "n/a";
  char b[32];
  std::snprintf(b, sizeof b, "%.4f", v);
  return b;
}

}  // namespace

int cmd_eval(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--model", "-m", true, true, "model to evaluate (repeat to compare, e.g. FP32 and INT8)"},
      {"--images", "", true, false, "folder of images"},
      {"--masks", "", true, false, "folder of ground-truth masks (1 traversable, 0 not, 255 ignore)"},
      {"--objects", "", true, false, "folder of inserted-obstacle masks: object-centric FPR"},
      {"--threads", "-t", true, false, "inference threads (default 1)"},
      {"--csv", "", true, false, "write the metric table as CSV"},
      {"--json", "", true, false, "write the metrics as JSON"},
      {"--fpr-csv", "", true, false, "write the object-centric FPR sweep as CSV (needs --objects)"},
      {"--pr-curve", "", true, false, "FILE.png: precision-recall curves of every model"},
      {"--density", "", true, false, "FILE.png: score densities, traversable vs non-traversable, per model"},
      {"--fpr-plot", "", true, false, "FILE.png: object-centric FPR vs threshold, every model (needs --objects)"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet eval: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet eval --model M [--model M2 ...] --images DIR --masks DIR [--objects DIR]\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (!args.has("--model") || !args.has("--images") || !args.has("--masks")) {
    std::fprintf(stderr, "synet eval: --model, --images and --masks are required (see --help)\n");
    return 2;
  }
  std::vector<std::unique_ptr<ModelEval>> models;
  for (const std::string& path : args.all("--model")) {
    auto e = std::make_unique<ModelEval>();
    e->path = path;
    auto model = load_model_any(path, {});
    if (!model.ok()) {
      std::fprintf(stderr, "synet eval: %s: %s\n", path.c_str(), model.status().to_string().c_str());
      return 1;
    }
    e->model = *model;
    SessionOptions so;
    if (args.has("--threads")) so.num_threads = std::atoi(args.get("--threads").c_str());
    auto session = Session::create(e->model, so);
    auto spec = app::preprocess_from_model(*e->model);
    Status st = session.ok() ? (spec.ok() ? Status() : spec.status()) : session.status();
    if (!st.ok()) {
      std::fprintf(stderr, "synet eval: %s: %s\n", path.c_str(), st.to_string().c_str());
      return 1;
    }
    e->session = std::move(*session);
    e->pre = std::make_unique<app::Preprocessor>(*spec);
    auto mapper = app::ScoreMapper::create(e->model->outputs()[0].shape, {});
    if (!mapper.ok()) {
      std::fprintf(stderr, "synet eval: %s: %s\n", path.c_str(), mapper.status().to_string().c_str());
      return 1;
    }
    e->mapper = std::make_unique<app::ScoreMapper>(std::move(*mapper));
    e->in = *e->session->input(e->model->inputs()[0].name);
    e->out = *e->session->output(e->model->outputs()[0].name);
    models.push_back(std::move(e));
  }
  const auto images = app::list_images(args.get("--images"));
  if (images.empty()) {
    std::fprintf(stderr, "synet eval: no images in '%s'\n", args.get("--images").c_str());
    return 1;
  }
  int used = 0, skipped = 0;
  cv::Mat scores;
  for (const std::string& f : images) {
    const cv::Mat img = cv::imread(f, cv::IMREAD_COLOR);
    const std::string mask_path = find_mask(args.get("--masks"), f);
    const cv::Mat mask = mask_path.empty() ? cv::Mat() : cv::imread(mask_path, cv::IMREAD_GRAYSCALE);
    cv::Mat objects;
    if (args.has("--objects")) {
      const std::string op = find_mask(args.get("--objects"), f);
      if (!op.empty()) objects = cv::imread(op, cv::IMREAD_GRAYSCALE);
    }
    const char* why = img.empty() ? "unreadable image" : mask.empty() ? "no readable mask" : mask.size() != img.size() ? "mask size differs from the image" : nullptr;
    if (why == nullptr && !objects.empty() && objects.size() != img.size()) why = "object mask size differs from the image";
    if (why != nullptr) {
      std::fprintf(stderr, "synet eval: skipping %s: %s\n", f.c_str(), why);
      ++skipped;
      continue;
    }
    for (auto& m : models) {
      Status st = score_image(*m, img, &scores);
      if (!st.ok()) {
        std::fprintf(stderr, "synet eval: %s on %s: %s\n", m->path.c_str(), f.c_str(), st.to_string().c_str());
        return 1;
      }
      m->pixels.add(scores.ptr<float>(), mask.ptr<uint8_t>(), mask.total());
      if (!objects.empty()) m->objects.add(scores.ptr<float>(), objects.ptr<uint8_t>(), objects.total());
      ++m->images;
    }
    ++used;
  }
  if (used == 0) {
    std::fprintf(stderr, "synet eval: no image had a usable mask (%d skipped)\n", skipped);
    return 1;
  }
  std::printf("%d images (%d skipped); positive = traversable; PRE/REC/FPR/FNR at the MaxF threshold\n\n", used, skipped);
  std::printf("  %-32s %8s %8s %8s %8s %8s %8s %8s %9s\n", "model", "AUROC", "MaxF", "AP", "PRE", "REC", "FPR", "FNR", "thresh");
  std::string csv = "model,auroc,maxf,ap,precision,recall,fpr,fnr,threshold,positives,negatives\n";
  std::string json = "{\"images\":" + std::to_string(used) + ",\"models\":[";
  for (size_t i = 0; i < models.size(); ++i) {
    const eval::PixelMetrics r = models[i]->pixels.compute();
    std::printf("  %-32s %8s %8s %8s %8s %8s %8s %8s %9s\n", fs::path(models[i]->path).filename().string().c_str(),
                fmt(r.auroc).c_str(), fmt(r.max_f).c_str(), fmt(r.ap).c_str(), fmt(r.precision).c_str(),
                fmt(r.recall).c_str(), fmt(r.fpr).c_str(), fmt(r.fnr).c_str(), fmt(r.threshold).c_str());
    csv += models[i]->path + "," + fmt(r.auroc) + "," + fmt(r.max_f) + "," + fmt(r.ap) + "," + fmt(r.precision) + "," +
           fmt(r.recall) + "," + fmt(r.fpr) + "," + fmt(r.fnr) + "," + fmt(r.threshold) + "," + std::to_string(r.positives) +
           "," + std::to_string(r.negatives) + "\n";
    json += std::string(i ? "," : "") + "{\"model\":" + json_string(models[i]->path) + ",\"auroc\":" + json_number(r.auroc) +
            ",\"maxf\":" + json_number(r.max_f) + ",\"ap\":" + json_number(r.ap) + ",\"precision\":" +
            json_number(r.precision) + ",\"recall\":" + json_number(r.recall) + ",\"fpr\":" + json_number(r.fpr) +
            ",\"fnr\":" + json_number(r.fnr) + ",\"threshold\":" + json_number(r.threshold) + "}";
  }
  json += "]}\n";
  auto write = [](const std::string& path, const std::string& text) {
    std::ofstream f(path);
    f << text;
    if (!f) std::fprintf(stderr, "synet eval: cannot write '%s'\n", path.c_str());
    return static_cast<bool>(f);
  };
  auto report = [](const Status& st) {
    if (!st.ok()) std::fprintf(stderr, "synet eval: %s\n", st.to_string().c_str());
    return st.ok();
  };
  bool ok = true;
  if (args.has("--csv")) ok &= write(args.get("--csv"), csv);
  if (args.has("--json")) ok &= write(args.get("--json"), json);
  if (args.has("--objects")) {
    std::vector<double> thresholds;
    for (int k = 0; k <= 40; ++k) thresholds.push_back(-1.0 + 0.05 * k);
    std::string fcsv = "threshold";
    for (auto& m : models) fcsv.append(",").append(m->path);
    fcsv += "\n";
    std::printf("\nobject-centric FPR (inside inserted obstacles; lower is better)\n  %-10s", "threshold");
    for (auto& m : models) std::printf(" %14s", fs::path(m->path).filename().string().substr(0, 14).c_str());
    std::printf("\n");
    std::vector<std::vector<eval::FprPoint>> curves;
    for (auto& m : models) curves.push_back(m->objects.curve(thresholds));
    for (size_t k = 0; k < thresholds.size(); ++k) {
      char t[32];
      std::snprintf(t, sizeof t, "%.2f", thresholds[k]);
      fcsv += t;
      if (k % 4 == 0) std::printf("  %-10s", t);
      for (auto& c : curves) {
        // append, not "," + string: GCC 12 -O3 raises a false -Wrestrict on that form.
        fcsv.append(",").append(fmt(c[k].fpr));
        if (k % 4 == 0) std::printf(" %14s", fmt(c[k].fpr).c_str());
      }
      fcsv += "\n";
      if (k % 4 == 0) std::printf("\n");
    }
    if (args.has("--fpr-csv")) ok &= write(args.get("--fpr-csv"), fcsv);
    if (args.has("--fpr-plot")) {
      std::vector<app::Series> lines;
      for (size_t i = 0; i < models.size(); ++i) {
        app::Series se{fs::path(models[i]->path).filename().string(), {}, {}};
        for (const auto& p : curves[i]) {
          se.x.push_back(p.threshold);
          se.y.push_back(p.fpr);
        }
        lines.push_back(std::move(se));
      }
      app::PlotSpec ps{"object-centric FPR (inserted obstacles)", "threshold", "FPR", -1, 1, 0, 1, 640, 420};
      ok &= report(app::plot_lines(ps, lines, args.get("--fpr-plot")));
    }
  }
  if (args.has("--pr-curve")) {
    std::vector<app::Series> lines;
    for (auto& m : models) {
      app::Series se{fs::path(m->path).filename().string(), {}, {}};
      m->pixels.pr_curve(&se.x, &se.y);
      lines.push_back(std::move(se));
    }
    app::PlotSpec ps{"precision-recall (positive = traversable)", "recall", "precision", 0, 1, 0, 1, 640, 420};
    ok &= report(app::plot_lines(ps, lines, args.get("--pr-curve")));
  }
  if (args.has("--density")) {
    std::vector<app::Series> lines;
    for (auto& m : models) {
      std::vector<double> c, p, n;
      m->pixels.densities(80, &c, &p, &n);
      const std::string name = fs::path(m->path).filename().string();
      lines.push_back({name + " traversable", c, p});
      lines.push_back({name + " non-trav.", c, n});
    }
    app::PlotSpec ps{"score density", "score", "fraction of pixels", -1, 1, 0, 0, 640, 420};
    ok &= report(app::plot_lines(ps, lines, args.get("--density")));
  }
  return ok ? 0 : 1;
}

}  // namespace synet::cli
