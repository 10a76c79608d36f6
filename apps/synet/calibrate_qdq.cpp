#include "calibrate_qdq.h"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <memory>
#include <set>

#include "onnx_import.h"
#include "qdq_export.h"
#include "qdq_plan.h"
#include "trt_cache.h"
#include "synet/synet.h"

namespace synet::cli {

namespace {

// An unfused import of the ONNX file, and the ranges of `names` (its tensors)
// observed over the calibration images with the calibration's own method.
struct UnfusedObservation {
  Graph graph;
  std::vector<calib::QuantParams> ranges;  // parallel to the names asked for
};

using TensorPick = std::function<Expected<std::vector<int32_t>>(const Graph&)>;

Expected<UnfusedObservation> observe_unfused_tensors(const QdqRequest& req, const TensorPick& pick) {
  SYNET_ASSIGN_OR_RETURN(ImportOptions io, parse_input_shape_args(req.input_shapes));
  io.fuse = false;
  UnfusedObservation out;
  SYNET_ASSIGN_OR_RETURN(out.graph, import_onnx_file(req.onnx_path, io));
  SYNET_ASSIGN_OR_RETURN(std::vector<int32_t> observed, pick(out.graph));
  if (observed.empty()) return out;
  Graph g = out.graph;
  std::vector<std::string> names;  // parallel to observed
  for (int32_t t : observed) {
    names.push_back(g.tensors[static_cast<size_t>(t)].name);
    if (std::find(g.outputs.begin(), g.outputs.end(), t) == g.outputs.end()) g.outputs.push_back(t);
  }
  SYNET_ASSIGN_OR_RETURN(std::shared_ptr<const Model> model, Model::from_graph(std::move(g)));
  SessionOptions so;
  so.num_threads = req.threads;
  SYNET_ASSIGN_OR_RETURN(std::unique_ptr<Session> session, Session::create(model, so));
  SYNET_ASSIGN_OR_RETURN(TensorView input, session->input(model->inputs()[0].name));
  app::Preprocessor pre(req.preprocess);
  // The same two passes as the main calibration (range_estimator.h).
  std::vector<calib::TensorHistogram> hist(names.size());
  for (int pass = 0; pass < 2; ++pass) {
    for (const cv::Mat* img : req.images) {
      SYNET_RETURN_IF_ERROR(pre.run(*img, input.data<float>()));
      SYNET_RETURN_IF_ERROR(session->run());
      for (size_t j = 0; j < names.size(); ++j) {
        SYNET_ASSIGN_OR_RETURN(TensorView v, session->output(names[j]));
        const std::span<const float> x(v.data<float>(), static_cast<size_t>(v.numel()));
        if (pass == 0) hist[j].observe_range(x);
        else hist[j].observe(x);
      }
    }
    if (pass == 0)
      for (auto& h : hist) h.start_histogram();
  }
  for (auto& h : hist) out.ranges.push_back(calib::uint8_params(calib::choose_range(h, req.method, req.percentile)));
  return out;
}

Expected<const Node*> unfused_conv(const Graph& g, const std::string& c) {
  auto it = std::find_if(g.nodes.begin(), g.nodes.end(),
                         [&](const Node& n) { return n.op == OpType::kConv && n.name == c; });
  if (it == g.nodes.end()) return Internal("the unfused import has no Conv '" + c + "'");
  return &*it;
}

// What the fused graph lacks: each residual Conv's own output (before its
// Add), by Conv name, and for each Conv the importer split by its Concat's
// inputs (pass_fuse_resize_conv) the whole weight and the Concat's range.
struct Unfused {
  std::map<std::string, calib::QuantParams> pre_add;
  std::map<std::string, calib::QdqSplitConv> split;
};

Expected<Unfused> observe_unfused(const QdqRequest& req, const std::vector<std::string>& residual,
                                  const std::vector<std::string>& split) {
  Unfused out;
  if (residual.empty() && split.empty()) return out;
  // The observed tensors: residual Convs' outputs, then split Convs' inputs.
  auto pick = [&](const Graph& g) -> Expected<std::vector<int32_t>> {
    std::vector<int32_t> t;
    for (const std::string& c : residual) {
      SYNET_ASSIGN_OR_RETURN(const Node* n, unfused_conv(g, c));
      t.push_back(n->outputs[0]);
    }
    for (const std::string& c : split) {
      SYNET_ASSIGN_OR_RETURN(const Node* n, unfused_conv(g, c));
      t.push_back(n->inputs[0]);
    }
    return t;
  };
  SYNET_ASSIGN_OR_RETURN(UnfusedObservation obs, observe_unfused_tensors(req, pick));
  for (size_t j = 0; j < residual.size(); ++j) out.pre_add[residual[j]] = obs.ranges[j];
  for (size_t j = 0; j < split.size(); ++j) {
    SYNET_ASSIGN_OR_RETURN(const Node* n, unfused_conv(obs.graph, split[j]));
    calib::QdqSplitConv& s = out.split[split[j]];
    const TensorInfo& w = obs.graph.tensors[static_cast<size_t>(n->inputs[1])];
    s.w_shape = w.shape;
    s.weights.assign(w.as<float>(), w.as<float>() + w.shape.numel());
    if (n->inputs.size() > 2 && n->inputs[2] >= 0) {
      const TensorInfo& b = obs.graph.tensors[static_cast<size_t>(n->inputs[2])];
      s.bias.assign(b.as<float>(), b.as<float>() + b.shape.numel());
    }
    s.x = obs.ranges[residual.size() + j];
  }
  return out;
}

calib::Range range_of(const calib::QuantParams& p) {
  return calib::Range{-p.zero_point * p.scale, (255 - p.zero_point) * p.scale};
}

}  // namespace

Status write_calibration_trt_cache(const QdqRequest& req, const std::vector<int32_t>& observed,
                                  const std::string& path) {
  std::vector<std::pair<std::string, calib::Range>> ranges;
  const std::vector<std::string> split = calib::split_convs(*req.fp32);
  const std::string& src = req.onnx_path;
  const bool from_onnx = src.size() >= 5 && src.compare(src.size() - 5, 5, ".onnx") == 0;
  std::set<std::string> onnx_names;
  if (!split.empty() && !from_onnx) {
    // A deploy file has no ONNX names for the split Concats: leave out our
    // own ResizeConv outputs and say what TensorRT will not find.
    for (int32_t t : observed) {
      bool ours = false;
      for (const Node& n : req.fp32->nodes)
        if (n.op == OpType::kResizeConv && n.outputs[0] == t) ours = true;
      if (!ours) ranges.emplace_back(req.fp32->tensors[static_cast<size_t>(t)].name, range_of(req.ranges->at(t)));
    }
    std::fprintf(stderr,
                 "synet calibrate: warning: --trt-cache from a deploy file has no range for the Concat input of "
                 "%zu split Conv(s) (calibrate the .onnx file for those)\n",
                 split.size());
  } else if (!split.empty()) {
    // A split Conv's Concat and its Resize outputs exist only in the ONNX
    // file, and its ResizeConv outputs only in ours: observe the first on
    // an unfused import, and keep only names the file has.
    auto pick = [&](const Graph& g) -> Expected<std::vector<int32_t>> {
      std::vector<int32_t> t;
      for (const std::string& c : split) {
        SYNET_ASSIGN_OR_RETURN(const Node* n, unfused_conv(g, c));
        t.push_back(n->inputs[0]);
        for (const Node& k : g.nodes)
          if (k.op == OpType::kConcat && !k.outputs.empty() && k.outputs[0] == n->inputs[0])
            t.insert(t.end(), k.inputs.begin(), k.inputs.end());
      }
      return t;
    };
    SYNET_ASSIGN_OR_RETURN(UnfusedObservation obs, observe_unfused_tensors(req, pick));
    SYNET_ASSIGN_OR_RETURN(std::vector<int32_t> picked, pick(obs.graph));
    for (const TensorInfo& t : obs.graph.tensors) onnx_names.insert(t.name);
    std::set<std::string> seen;
    for (int32_t t : observed) {
      const std::string& name = req.fp32->tensors[static_cast<size_t>(t)].name;
      if (onnx_names.count(name) && seen.insert(name).second) ranges.emplace_back(name, range_of(req.ranges->at(t)));
    }
    for (size_t j = 0; j < picked.size(); ++j) {
      const std::string& name = obs.graph.tensors[static_cast<size_t>(picked[j])].name;
      if (seen.insert(name).second) ranges.emplace_back(name, range_of(obs.ranges[j]));
    }
  } else {
    for (int32_t t : observed)
      ranges.emplace_back(req.fp32->tensors[static_cast<size_t>(t)].name, range_of(req.ranges->at(t)));
  }
  std::FILE* f = std::fopen(path.c_str(), "w");
  const std::string text = calib::trt_calibration_cache(ranges);
  const bool ok = f != nullptr && std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (f != nullptr) std::fclose(f);
  if (!ok) return IoError("cannot write '" + path + "'");
  return {};
}

Status write_calibration_qdq(const QdqRequest& req) {
  const std::vector<std::string> residual = calib::qdq_residual_convs(*req.fp32, *req.int8);
  const std::vector<std::string> split = calib::qdq_split_convs(*req.fp32, *req.int8);
  SYNET_ASSIGN_OR_RETURN(Unfused unfused, observe_unfused(req, residual, split));
  SYNET_ASSIGN_OR_RETURN(calib::QdqPlan plan,
                         calib::plan_qdq(*req.fp32, *req.int8, *req.ranges, unfused.pre_add, unfused.split));
  calib::QdqExportOptions options;
  for (const Node& n : req.fp32->nodes)
    if (n.op == OpType::kBatchNormalization) options.unfolded_batchnorms.insert(n.name);
  calib::QdqExportSummary sum;
  SYNET_RETURN_IF_ERROR(calib::write_qdq_onnx(req.onnx_path, plan, req.out_path, options, &sum));
  std::printf(
      "wrote %s (QDQ ONNX, opset %lld): %d Conv(s) with int8 weights, %d linear layer(s) (MatMul / Gemm) "
      "with int8 weights, %d activation Q/DQ pairs, %d BatchNormalization folded, %zu residual range(s) "
      "and %zu split Conv(s) from an unfused pass\n",
      req.out_path.c_str(), static_cast<long long>(sum.opset), sum.convs, sum.linears, sum.qdq_pairs,
      sum.folded_batchnorm, residual.size(), split.size());
  for (const std::string& n : plan.float_in_qdq)
    std::printf("  QDQ: attention '%s' has INT8 scores here but runs in float in the QDQ model\n", n.c_str());
  return {};
}

}  // namespace synet::cli
