#include "calibrate_qdq.h"

#include <algorithm>
#include <cstdio>
#include <memory>

#include "onnx_import.h"
#include "qdq_export.h"
#include "qdq_plan.h"
#include "synet/synet.h"

namespace synet::cli {

namespace {

// Ranges of each residual Conv's own output (before its Add), by Conv name,
// observed on an unfused import over the calibration images.
Expected<std::map<std::string, calib::QuantParams>> observe_pre_add(const QdqRequest& req,
                                                                    const std::vector<std::string>& convs) {
  std::map<std::string, calib::QuantParams> out;
  if (convs.empty()) return out;
  SYNET_ASSIGN_OR_RETURN(ImportOptions io, parse_input_shape_args(req.input_shapes));
  io.fuse = false;
  SYNET_ASSIGN_OR_RETURN(Graph g, import_onnx_file(req.onnx_path, io));
  std::vector<std::string> names;  // the observed tensors, parallel to convs
  for (const std::string& c : convs) {
    auto it = std::find_if(g.nodes.begin(), g.nodes.end(),
                           [&](const Node& n) { return n.op == OpType::kConv && n.name == c; });
    if (it == g.nodes.end()) return Internal("the unfused import has no Conv '" + c + "'");
    const int32_t t = it->outputs[0];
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
  for (size_t j = 0; j < convs.size(); ++j)
    out[convs[j]] = calib::uint8_params(calib::choose_range(hist[j], req.method, req.percentile));
  return out;
}

}  // namespace

Status write_calibration_qdq(const QdqRequest& req) {
  const std::vector<std::string> residual = calib::qdq_residual_convs(*req.fp32, *req.int8);
  SYNET_ASSIGN_OR_RETURN(auto pre_add, observe_pre_add(req, residual));
  SYNET_ASSIGN_OR_RETURN(calib::QdqPlan plan, calib::plan_qdq(*req.fp32, *req.int8, *req.ranges, pre_add));
  calib::QdqExportOptions options;
  for (const Node& n : req.fp32->nodes)
    if (n.op == OpType::kBatchNormalization) options.unfolded_batchnorms.insert(n.name);
  calib::QdqExportSummary sum;
  SYNET_RETURN_IF_ERROR(calib::write_qdq_onnx(req.onnx_path, plan, req.out_path, options, &sum));
  std::printf("wrote %s (QDQ ONNX, opset %lld): %d Conv(s) with int8 weights, %d linear layer(s) (MatMul / Gemm) "
              "with int8 weights, %d activation Q/DQ pairs, %d BatchNormalization folded, %zu residual range(s) "
              "from an unfused pass\n",
              req.out_path.c_str(), static_cast<long long>(sum.opset), sum.convs, sum.linears, sum.qdq_pairs,
              sum.folded_batchnorm, residual.size());
  for (const std::string& n : plan.float_in_qdq)
    std::printf("  QDQ: attention '%s' has INT8 scores here but runs in float in the QDQ model\n", n.c_str());
  return {};
}

}  // namespace synet::cli
