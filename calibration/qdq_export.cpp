#include "qdq_export.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <map>
#include <unordered_map>
#include <unordered_set>

#include "onnx_model.h"
#include "str_cat.h"

namespace synet::calib {

namespace {

using onnx::GraphProto;
using onnx::NodeProto;
using onnx::TensorProto;

// The importer's node naming (onnx_graph_builder.cpp): the plan's names come
// from our graph, so unnamed ONNX nodes must be named the same way here.
std::string importer_node_name(const NodeProto& n, int index) {
  return n.name().empty() ? cat(n.op_type(), "_", index) : n.name();
}

// Must match graph_quantizer.cpp's quantize_weights: our kernels run these
// exact int8 values and scales, so the export must carry the same.
void quantize_rows(const QdqConv& c, std::vector<int8_t>* q, std::vector<float>* scales) {
  const int64_t m = c.w_shape[0];
  *scales = int8_weight_scales(c.weights, m);
  q->resize(c.weights.size());
  const size_t per = c.weights.size() / static_cast<size_t>(m);
  for (size_t r = 0; r < static_cast<size_t>(m); ++r)
    for (size_t k = 0; k < per; ++k) {
      const float v = std::nearbyint(c.weights[r * per + k] / (*scales)[r]);
      (*q)[r * per + k] = static_cast<int8_t>(std::clamp(v, -127.f, 127.f));
    }
}

class Rewriter {
 public:
  Rewriter(GraphProto* g, const QdqExportOptions& o) : g_(g), options_(o) {
    for (const auto& t : g->initializer()) used_.insert(t.name());
    for (const auto& v : g->input()) used_.insert(v.name());
    for (int i = 0; i < g->node_size(); ++i) {
      const NodeProto& n = g->node(i);
      used_.insert(n.name());
      by_name_[importer_node_name(n, i)] = i;
      for (const auto& out : n.output()) {
        used_.insert(out);
        producer_[out] = i;
      }
      for (const auto& in : n.input())
        if (!in.empty()) consumers_[in].push_back(i);
    }
    for (const auto& v : g->output()) graph_outputs_.insert(v.name());
  }

  Status plan_conv(const QdqConv& c) {
    auto it = by_name_.find(c.node);
    if (it == by_name_.end()) return InvalidArgument(cat("QDQ export: no node '", c.node, "' in the ONNX file"));
    NodeProto* conv = g_->mutable_node(it->second);
    if (conv->op_type() != "Conv" || !is_default_onnx_domain(conv->domain()) || conv->input_size() < 2 ||
        conv->output_size() != 1)
      return InvalidArgument(cat("QDQ export: node '", c.node, "' is not a Conv"));
    const std::string where = cat("QDQ export: Conv '", c.node, "': ");
    std::string cur = conv->output(0);
    // BatchNormalization folded by the importer: fold it here too.
    if (const int bi = sole_consumer_index(cur);
        bi >= 0 && g_->node(bi).op_type() == "BatchNormalization" &&
        !options_.unfolded_batchnorms.count(importer_node_name(g_->node(bi), bi))) {
      const NodeProto* bn = &g_->node(bi);
      removed_.insert(bi);
      cur = bn->output(0);
      conv->set_output(0, cur);
      ++summary_.folded_batchnorm;
    }
    if (c.residual) {
      const NodeProto* add = sole_consumer(cur);
      if (add == nullptr || add->op_type() != "Add" || add->input_size() != 2)
        return InvalidArgument(where + "its output does not go into one Add as in the imported graph");
      const std::string other = add->input(0) == cur ? add->input(1) : add->input(0);
      SYNET_RETURN_IF_ERROR(want_qdq(cur, c.conv_out));
      SYNET_RETURN_IF_ERROR(want_qdq(other, c.r));
      cur = add->output(0);
    }
    if (!c.activation.empty()) {
      const NodeProto* act = sole_consumer(cur);
      const char* op = c.activation == "relu" ? "Relu" : "Clip";
      if (act == nullptr || act->op_type() != op)
        return InvalidArgument(cat(where, "expected its ", op, " after it as in the imported graph"));
      cur = act->output(0);
    }
    SYNET_RETURN_IF_ERROR(want_qdq(conv->input(0), c.x));
    if (!c.y_float || options_.quantize_float_outputs) SYNET_RETURN_IF_ERROR(want_qdq(cur, c.y));
    quantize_constants(c, conv);
    ++summary_.convs;
    return {};
  }

  // Inserts the activation Q/DQ pairs, drops what became dead, in node order.
  void finish() {
    std::vector<NodeProto> nodes = std::move(prologue_);
    // A tensor with no producer (graph input, initializer): Q/DQ first,
    // every consumer rewired to the DQ output.
    for (const auto& [name, p] : qdq_) {
      if (producer_.count(name)) continue;
      const std::string dq = unique(name + "_dq");
      for (int i = 0; i < g_->node_size(); ++i)
        for (auto& in : *g_->mutable_node(i)->mutable_input())
          if (in == name) in = dq;
      emit_qdq(name, dq, p, &nodes);
    }
    // A produced tensor keeps its name on the DQ output, so its consumers
    // and graph outputs need no change; the producer writes NAME_float.
    for (int i = 0; i < g_->node_size(); ++i) {
      if (removed_.count(i)) continue;
      NodeProto n = g_->node(i);
      std::vector<std::pair<std::string, std::string>> after;
      for (auto& out : *n.mutable_output()) {
        auto q = qdq_.find(out);
        if (q == qdq_.end()) continue;
        const std::string original = out;
        out = unique(original + "_float");
        after.emplace_back(out, original);
      }
      nodes.push_back(std::move(n));
      for (const auto& [src, dst] : after) emit_qdq(src, dst, qdq_.at(dst), &nodes);
    }
    g_->clear_node();
    for (auto& n : nodes) *g_->add_node() = std::move(n);
    drop_unused();
  }

  QdqExportSummary summary() const { return summary_; }

 private:
  // The one node reading t (-1: none, several, or t is also a graph output).
  int sole_consumer_index(const std::string& t) const {
    auto it = consumers_.find(t);
    if (it == consumers_.end() || it->second.size() != 1 || graph_outputs_.count(t)) return -1;
    return it->second[0];
  }
  const NodeProto* sole_consumer(const std::string& t) const {
    const int i = sole_consumer_index(t);
    return i < 0 ? nullptr : &g_->node(i);
  }

  std::string unique(const std::string& base) {
    std::string name = base;
    for (int k = 1; used_.count(name); ++k) name = cat(base, "_", k);
    used_.insert(name);
    return name;
  }

  Status want_qdq(const std::string& t, const QuantParams& p) {
    auto [it, fresh] = qdq_.emplace(t, p);
    if (!fresh && (it->second.scale != p.scale || it->second.zero_point != p.zero_point))
      return Internal(cat("QDQ export: tensor '", t, "' got two different ranges (a SyNeT-RT bug)"));
    return {};
  }

  std::string add_initializer(const std::string& base, int type, const std::vector<int64_t>& dims, const void* bytes,
                              size_t nbytes) {
    TensorProto* t = g_->add_initializer();
    t->set_name(unique(base));
    t->set_data_type(type);
    for (int64_t d : dims) t->add_dims(d);
    t->set_raw_data(bytes, nbytes);
    return t->name();
  }

  NodeProto make_node(const std::string& op, const std::string& name, std::vector<std::string> in, std::string out) {
    NodeProto n;
    n.set_op_type(op);
    n.set_name(unique(name));
    for (auto& s : in) n.add_input(std::move(s));
    n.add_output(std::move(out));
    return n;
  }

  void emit_qdq(const std::string& src, const std::string& dst, const QuantParams& p, std::vector<NodeProto>* nodes) {
    const uint8_t zp = static_cast<uint8_t>(p.zero_point);
    const std::string s = add_initializer(dst + "_scale", TensorProto::FLOAT, {}, &p.scale, sizeof p.scale);
    const std::string z = add_initializer(dst + "_zero_point", TensorProto::UINT8, {}, &zp, 1);
    const std::string q = unique(dst + "_quantized");
    nodes->push_back(make_node("QuantizeLinear", dst + "_QuantizeLinear", {src, s, z}, q));
    nodes->push_back(make_node("DequantizeLinear", dst + "_DequantizeLinear", {q, s, z}, dst));
    ++summary_.qdq_pairs;
  }

  // Weights -> int8 + per-channel DQ; bias -> int32 (scale x_scale * w_scale) + DQ.
  void quantize_constants(const QdqConv& c, NodeProto* conv) {
    std::vector<int8_t> wq;
    std::vector<float> ws;
    quantize_rows(c, &wq, &ws);
    const int64_t m = c.w_shape[0];
    std::vector<int64_t> dims(c.w_shape.dims.begin(), c.w_shape.dims.begin() + c.w_shape.rank);
    auto per_axis_dq = [&](const std::string& what, const std::string& q, const std::string& s, const std::string& z) {
      NodeProto dq = make_node("DequantizeLinear", c.node + "_" + what + "_DequantizeLinear", {q, s, z},
                               unique(c.node + "_" + what + "_dequantized"));
      auto* axis = dq.add_attribute();
      axis->set_name("axis");
      axis->set_type(onnx::AttributeProto::INT);
      axis->set_i(0);
      prologue_.push_back(dq);
      return dq.output(0);
    };
    const std::vector<int8_t> wzp(static_cast<size_t>(m), 0);
    conv->set_input(1, per_axis_dq("weight",
                                   add_initializer(c.node + "_weight_int8", TensorProto::INT8, dims, wq.data(), wq.size()),
                                   add_initializer(c.node + "_weight_scale", TensorProto::FLOAT, {m}, ws.data(), ws.size() * 4),
                                   add_initializer(c.node + "_weight_zero_point", TensorProto::INT8, {m}, wzp.data(), wzp.size())));
    if (c.bias.empty()) return;
    std::vector<int32_t> bq(static_cast<size_t>(m)), bzp(static_cast<size_t>(m), 0);
    std::vector<float> bs(static_cast<size_t>(m));
    for (size_t r = 0; r < bq.size(); ++r) {
      bs[r] = c.x.scale * ws[r];
      const double v = std::nearbyint(static_cast<double>(c.bias[r]) / static_cast<double>(bs[r]));
      bq[r] = static_cast<int32_t>(std::clamp(v, static_cast<double>(INT32_MIN), static_cast<double>(INT32_MAX)));
    }
    const std::string b = per_axis_dq("bias",
                                      add_initializer(c.node + "_bias_int32", TensorProto::INT32, {m}, bq.data(), bq.size() * 4),
                                      add_initializer(c.node + "_bias_scale", TensorProto::FLOAT, {m}, bs.data(), bs.size() * 4),
                                      add_initializer(c.node + "_bias_zero_point", TensorProto::INT32, {m}, bzp.data(), bzp.size() * 4));
    if (conv->input_size() < 3) conv->add_input(b);
    else conv->set_input(2, b);
  }

  // Initializers (and their graph-input entries) and Constant nodes nothing reads any more.
  void drop_unused() {
    std::unordered_set<std::string> read;
    for (const auto& v : g_->output()) read.insert(v.name());
    for (const auto& n : g_->node())
      for (const auto& in : n.input()) read.insert(in);
    auto* nodes = g_->mutable_node();
    nodes->erase(std::remove_if(nodes->begin(), nodes->end(),
                                [&](const NodeProto& n) {
                                  return n.op_type() == "Constant" && n.output_size() == 1 && !read.count(n.output(0));
                                }),
                 nodes->end());
    std::unordered_set<std::string> dropped;
    auto* inits = g_->mutable_initializer();
    for (const auto& t : *inits)
      if (!read.count(t.name())) dropped.insert(t.name());
    inits->erase(std::remove_if(inits->begin(), inits->end(), [&](const TensorProto& t) { return dropped.count(t.name()); }),
                 inits->end());
    auto* inputs = g_->mutable_input();
    inputs->erase(std::remove_if(inputs->begin(), inputs->end(), [&](const auto& v) { return dropped.count(v.name()); }),
                  inputs->end());
  }

  GraphProto* g_;
  const QdqExportOptions& options_;
  QdqExportSummary summary_;
  std::unordered_set<std::string> used_, graph_outputs_;
  std::unordered_map<std::string, int> by_name_, producer_;
  std::unordered_map<std::string, std::vector<int>> consumers_;
  std::unordered_set<int> removed_;
  std::map<std::string, QuantParams> qdq_;  // ordered: deterministic output
  std::vector<NodeProto> prologue_;         // weight/bias DequantizeLinear, before everything
};

}  // namespace

Expected<std::string> qdq_onnx_bytes(std::span<const std::byte> onnx, const std::vector<QdqConv>& convs,
                                     const QdqExportOptions& options, QdqExportSummary* summary) {
  SYNET_ASSIGN_OR_RETURN(std::unique_ptr<onnx::ModelProto> model, parse_onnx_model(onnx));
  SYNET_ASSIGN_OR_RETURN(int64_t opset, check_onnx_header(*model));
  if (opset < 13)
    return Unsupported(cat("QDQ export needs ONNX opset >= 13 (per-channel DequantizeLinear); this model is opset ",
                           opset, ": re-export it with opset_version=13 or later"));
  for (const auto& t : model->graph().initializer())
    if (t.data_location() == TensorProto::EXTERNAL)
      return Unsupported(cat("QDQ export: initializer '", t.name(), "' has external data; re-export with weights inside"));
  Rewriter rw(model->mutable_graph(), options);
  for (const QdqConv& c : convs) SYNET_RETURN_IF_ERROR(rw.plan_conv(c));
  rw.finish();
  if (summary) {
    *summary = rw.summary();
    summary->opset = opset;
  }
  std::string out;
  if (!model->SerializeToString(&out)) return Internal("QDQ export: protobuf serialization failed");
  return out;
}

Status write_qdq_onnx(const std::string& onnx_path, const std::vector<QdqConv>& convs, const std::string& out_path,
                      const QdqExportOptions& options, QdqExportSummary* summary) {
  std::ifstream f(onnx_path, std::ios::binary);
  if (!f) return IoError(cat("cannot open ONNX file '", onnx_path, "'"));
  const std::string src((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(src.data()), src.size());
  SYNET_ASSIGN_OR_RETURN(std::string out, qdq_onnx_bytes(bytes, convs, options, summary));
  std::ofstream o(out_path, std::ios::binary | std::ios::trunc);
  if (!o || !o.write(out.data(), static_cast<std::streamsize>(out.size())))
    return IoError(cat("cannot write '", out_path, "'"));
  return {};
}

}  // namespace synet::calib
