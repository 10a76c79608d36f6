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
// exact int8 values and scales, so the export must carry the same. `w` is
// [rows, ...]: a Conv's [M, C/group, kh, kw], a linear layer's [F, K].
void quantize_rows(std::span<const float> w, int64_t rows, std::vector<int8_t>* q, std::vector<float>* scales) {
  *scales = int8_weight_scales(w, rows);
  q->resize(w.size());
  const size_t per = w.size() / static_cast<size_t>(rows);
  for (size_t r = 0; r < static_cast<size_t>(rows); ++r)
    for (size_t k = 0; k < per; ++k) {
      const float v = std::nearbyint(w[r * per + k] / (*scales)[r]);
      (*q)[r * per + k] = static_cast<int8_t>(std::clamp(v, -127.f, 127.f));
    }
}

// [rows, cols] -> [cols, rows].
std::vector<int8_t> transposed(const std::vector<int8_t>& a, int64_t rows, int64_t cols) {
  std::vector<int8_t> t(a.size());
  for (int64_t r = 0; r < rows; ++r)
    for (int64_t c = 0; c < cols; ++c) t[static_cast<size_t>(c * rows + r)] = a[static_cast<size_t>(r * cols + c)];
  return t;
}

// B as the ONNX node holds it: Gemm with transB = 1 [F, K], else [K, F].
std::vector<int64_t> onnx_b_dims(const QdqLinear& l) {
  return l.trans_b ? std::vector<int64_t>{l.features, l.k} : std::vector<int64_t>{l.k, l.features};
}

int64_t attr_int(const NodeProto& n, const std::string& name, int64_t fallback) {
  for (const auto& a : n.attribute())
    if (a.name() == name) return a.i();
  return fallback;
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

  // A MatMul / Gemm that is a QLinear in ours: int8 weights through a
  // per-feature DequantizeLinear, Q/DQ on its input, on its output only when
  // ours keeps that in uint8, and the bias as int32 through DequantizeLinear.
  // The bias must be int32: ONNX Runtime 1.30 fuses a float-output layer
  // (most of ours) only with a DQ on every input. It first turns MatMul + Add
  // into Gemm, and Gemm(DQ, DQ, float C) with no Q after it stays a float
  // Gemm; with an int32 C it becomes QGemm writing float. The rounding,
  // at most half a step of x_scale * w_scale, is far below an output level.
  Status plan_linear(const QdqLinear& l) {
    const char* op = l.gemm ? "Gemm" : "MatMul";
    auto it = by_name_.find(l.node);
    if (it == by_name_.end()) return InvalidArgument(cat("QDQ export: no node '", l.node, "' in the ONNX file"));
    NodeProto* mm = g_->mutable_node(it->second);
    if (mm->op_type() != op || !is_default_onnx_domain(mm->domain()) || mm->input_size() < 2 || mm->output_size() != 1)
      return InvalidArgument(cat("QDQ export: node '", l.node, "' is not a ", op));
    const std::string where = cat("QDQ export: ", op, " '", l.node, "': ");
    if (l.gemm && (attr_int(*mm, "transB", 0) != 0) != l.trans_b)
      return InvalidArgument(where + "its transB differs from the imported graph's");
    SYNET_ASSIGN_OR_RETURN(LinearSite site, linear_site(mm, l, where));
    SYNET_RETURN_IF_ERROR(check_weight_dims(*mm, l, where));
    SYNET_RETURN_IF_ERROR(want_qdq(mm->input(0), l.x));
    if (!l.y_float || options_.quantize_float_outputs) SYNET_RETURN_IF_ERROR(want_qdq(site.out, l.y));
    std::vector<int8_t> wq;
    std::vector<float> ws;
    quantize_rows(l.weights, l.features, &wq, &ws);
    // Our rows are [F, K]; MatMul and Gemm without transB hold B as [K, F]
    // with the features on axis 1.
    if (!l.trans_b) wq = transposed(wq, l.features, l.k);
    mm->set_input(1, weight_dq(l.node, onnx_b_dims(l), wq, ws, l.trans_b ? 0 : 1));
    if (!l.bias.empty()) site.bias_reader->set_input(site.bias_slot, bias_dq(l.node, l.bias, l.x.scale, ws));
    ++summary_.linears;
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
  // Where a linear layer's bias goes in (Gemm: C; MatMul: the constant side
  // of the Add ours fused) and the tensor after it, which is what ours
  // calibrated as the layer's output.
  struct LinearSite {
    NodeProto* bias_reader = nullptr;
    int bias_slot = 2;
    std::string out;
  };
  Expected<LinearSite> linear_site(NodeProto* mm, const QdqLinear& l, const std::string& where) {
    LinearSite site{mm, 2, mm->output(0)};
    if (l.gemm) {
      const bool has_c = mm->input_size() > 2 && !mm->input(2).empty();
      if (has_c == l.bias.empty()) return InvalidArgument(where + "its C differs from the imported graph's");
      return site;
    }
    if (!l.bias_add) return site;
    const int ai = sole_consumer_index(site.out);
    if (ai < 0 || g_->node(ai).op_type() != "Add" || g_->node(ai).input_size() != 2)
      return InvalidArgument(where + "its output does not go into one bias Add as in the imported graph");
    site.bias_reader = g_->mutable_node(ai);
    site.bias_slot = site.bias_reader->input(0) == site.out ? 1 : 0;
    site.out = site.bias_reader->output(0);
    return site;
  }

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

  // A per-axis DequantizeLinear of constants, placed before every node.
  std::string per_axis_dq(const std::string& node, const std::string& what, const std::string& q, const std::string& s,
                          const std::string& z, int axis) {
    NodeProto dq = make_node("DequantizeLinear", node + "_" + what + "_DequantizeLinear", {q, s, z},
                             unique(node + "_" + what + "_dequantized"));
    auto* a = dq.add_attribute();
    a->set_name("axis");
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(axis);
    prologue_.push_back(dq);
    return dq.output(0);
  }

  // int8 weights `wq` of shape `dims`, one scale per index of `axis`, zero point 0.
  std::string weight_dq(const std::string& node, const std::vector<int64_t>& dims, const std::vector<int8_t>& wq,
                        const std::vector<float>& ws, int axis) {
    const int64_t m = static_cast<int64_t>(ws.size());
    const std::vector<int8_t> wzp(ws.size(), 0);
    const std::string q = add_initializer(node + "_weight_int8", TensorProto::INT8, dims, wq.data(), wq.size());
    const std::string s = add_initializer(node + "_weight_scale", TensorProto::FLOAT, {m}, ws.data(), ws.size() * 4);
    const std::string z = add_initializer(node + "_weight_zero_point", TensorProto::INT8, {m}, wzp.data(), wzp.size());
    return per_axis_dq(node, "weight", q, s, z, axis);
  }

  // The bias as int32 with scale x_scale * w_scale[c], zero point 0: the form
  // ONNX Runtime's QDQ selectors fuse (QLinearConv, QGemm).
  std::string bias_dq(const std::string& node, const std::vector<float>& bias, float x_scale,
                      const std::vector<float>& ws) {
    const int64_t m = static_cast<int64_t>(bias.size());
    std::vector<int32_t> bq(bias.size()), bzp(bias.size(), 0);
    std::vector<float> bs(bias.size());
    for (size_t r = 0; r < bq.size(); ++r) {
      bs[r] = x_scale * ws[r];
      const double v = std::nearbyint(static_cast<double>(bias[r]) / static_cast<double>(bs[r]));
      bq[r] = static_cast<int32_t>(std::clamp(v, static_cast<double>(INT32_MIN), static_cast<double>(INT32_MAX)));
    }
    const std::string q = add_initializer(node + "_bias_int32", TensorProto::INT32, {m}, bq.data(), bq.size() * 4);
    const std::string s = add_initializer(node + "_bias_scale", TensorProto::FLOAT, {m}, bs.data(), bs.size() * 4);
    const std::string z = add_initializer(node + "_bias_zero_point", TensorProto::INT32, {m}, bzp.data(), bzp.size() * 4);
    return per_axis_dq(node, "bias", q, s, z, 0);
  }

  // Weights -> int8 + per-channel DQ (axis 0); bias -> int32 + DQ.
  void quantize_constants(const QdqConv& c, NodeProto* conv) {
    std::vector<int8_t> wq;
    std::vector<float> ws;
    const int64_t m = c.w_shape[0];
    quantize_rows(c.weights, m, &wq, &ws);
    const std::vector<int64_t> dims(c.w_shape.dims.begin(), c.w_shape.dims.begin() + c.w_shape.rank);
    conv->set_input(1, weight_dq(c.node, dims, wq, ws, 0));
    if (c.bias.empty()) return;
    const std::string b = bias_dq(c.node, c.bias, c.x.scale, ws);
    if (conv->input_size() < 3) conv->add_input(b);
    else conv->set_input(2, b);
  }

  // A B that is an initializer must have the layout the plan says (a
  // mismatch would transpose the weights silently); a computed B (Constant,
  // Transpose) is only replaced.
  Status check_weight_dims(const NodeProto& mm, const QdqLinear& l, const std::string& where) const {
    const std::vector<int64_t> want = onnx_b_dims(l);
    for (const auto& t : g_->initializer())
      if (t.name() == mm.input(1) && std::vector<int64_t>(t.dims().begin(), t.dims().end()) != want)
        return InvalidArgument(
            cat(where, "its weight '", t.name(), "' is not ", want[0], "x", want[1], " as in the imported graph"));
    if (l.weights.size() != static_cast<size_t>(l.k * l.features))
      return Internal(
          cat(where, "the plan has ", l.weights.size(), " weights for ", l.k, "x", l.features, " (a SyNeT-RT bug)"));
    return {};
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

Expected<std::string> qdq_onnx_bytes(std::span<const std::byte> onnx, const QdqPlan& plan, const QdqExportOptions& options,
                                     QdqExportSummary* summary) {
  SYNET_ASSIGN_OR_RETURN(std::unique_ptr<onnx::ModelProto> model, parse_onnx_model(onnx));
  SYNET_ASSIGN_OR_RETURN(int64_t opset, check_onnx_header(*model));
  if (opset < 13)
    return Unsupported(cat("QDQ export needs ONNX opset >= 13 (per-channel DequantizeLinear); this model is opset ",
                           opset, ": re-export it with opset_version=13 or later"));
  for (const auto& t : model->graph().initializer())
    if (t.data_location() == TensorProto::EXTERNAL)
      return Unsupported(cat("QDQ export: initializer '", t.name(), "' has external data; re-export with weights inside"));
  Rewriter rw(model->mutable_graph(), options);
  for (const QdqConv& c : plan.convs) SYNET_RETURN_IF_ERROR(rw.plan_conv(c));
  for (const QdqLinear& l : plan.linears) SYNET_RETURN_IF_ERROR(rw.plan_linear(l));
  rw.finish();
  if (summary) {
    *summary = rw.summary();
    summary->opset = opset;
  }
  std::string out;
  if (!model->SerializeToString(&out)) return Internal("QDQ export: protobuf serialization failed");
  return out;
}

Expected<std::string> qdq_onnx_bytes(std::span<const std::byte> onnx, const std::vector<QdqConv>& convs,
                                     const QdqExportOptions& options, QdqExportSummary* summary) {
  QdqPlan plan;
  plan.convs = convs;
  return qdq_onnx_bytes(onnx, plan, options, summary);
}

Status write_qdq_onnx(const std::string& onnx_path, const QdqPlan& plan, const std::string& out_path,
                      const QdqExportOptions& options, QdqExportSummary* summary) {
  std::ifstream f(onnx_path, std::ios::binary);
  if (!f) return IoError(cat("cannot open ONNX file '", onnx_path, "'"));
  const std::string src((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(src.data()), src.size());
  SYNET_ASSIGN_OR_RETURN(std::string out, qdq_onnx_bytes(bytes, plan, options, summary));
  std::ofstream o(out_path, std::ios::binary | std::ios::trunc);
  if (!o || !o.write(out.data(), static_cast<std::streamsize>(out.size())))
    return IoError(cat("cannot write '", out_path, "'"));
  return {};
}

}  // namespace synet::calib
