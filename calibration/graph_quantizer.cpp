#include "graph_quantizer.h"

#include <algorithm>
#include <cmath>
#include <span>

#include "linear_match.h"
#include "passes.h"
#include "quantize_concat.h"

namespace synet::calib {

namespace {

constexpr int kX = 0, kW = 1, kB = 2, kResidual = 3;

int32_t input_at(const Node& n, int i) { return static_cast<size_t>(i) < n.inputs.size() ? n.inputs[i] : -1; }

bool is_linear(const Node& n) { return n.op == OpType::kMatMul || n.op == OpType::kGemm; }

// The fused attention's Q and K (inputs 0 and 1): calibrated, quantized
// inside the op (attention_op.cpp), never as uint8 tensors of the graph.
constexpr int kAttnQ = 0, kAttnK = 1;

// A ResizeConv (a PSP branch split off its Conv by the importer) runs its
// GEMM on the uint8 small map with int8 weights; its output stays float.
bool resize_conv_quantizable(const Graph& g, const Node& n) {
  const int32_t w = input_at(n, kW), x = input_at(n, kX);
  return n.inputs.size() <= 3 && w >= 0 && x >= 0 && g.tensors[static_cast<size_t>(w)].is_constant() &&
         g.tensors[static_cast<size_t>(w)].dtype == DType::kFloat32 &&
         g.tensors[static_cast<size_t>(x)].dtype == DType::kFloat32;
}

bool quantizable(const Graph& g, const Node& n, const std::set<std::string>& keep, bool int8_attention) {
  if (keep.count(n.name)) return false;
  if (n.op == OpType::kConv) return conv_fp32_reason(g, n).empty();
  if (n.op == OpType::kResizeConv) return resize_conv_quantizable(g, n);
  if (n.op == OpType::kAttention)
    return int8_attention && n.inputs.size() == 3 && n.find_attr("q_scale") == nullptr;
  return is_linear(n) && linear_fp32_reason(g, n).empty();
}

// The symmetric int8 scale of the range uint8 params p stand for: the larger
// side of [-zp · scale, (255 - zp) · scale] over 127 levels.
float symmetric_scale(const QuantParams& p) {
  const float lo = static_cast<float>(p.zero_point) * p.scale, hi = static_cast<float>(255 - p.zero_point) * p.scale;
  return std::max(lo, hi) / 127.f;
}

// int8 weights [m, ...] with per-row scale max|w| / 127 (an all-zero row: 1).
void quantize_weights(std::span<const float> all, int64_t m, std::vector<int8_t>* q, std::vector<float>* scales) {
  *scales = int8_weight_scales(all, m);
  q->resize(all.size());
  const size_t per = all.size() / static_cast<size_t>(m);
  for (size_t r = 0; r < static_cast<size_t>(m); ++r)
    for (size_t k = 0; k < per; ++k) {
      const float v = std::nearbyint(all[r * per + k] / (*scales)[r]);
      (*q)[r * per + k] = static_cast<int8_t>(std::clamp(v, -127.f, 127.f));
    }
}

}  // namespace

std::string conv_fp32_reason(const Graph& g, const Node& n) {
  if (n.op != OpType::kConv) return "not a Conv";
  const std::string act = n.attr_string("activation", "");
  if (!act.empty() && act != "relu" && act != "clip") return "activation '" + act + "' has no INT8 epilogue";
  const int32_t w = input_at(n, kW), x = input_at(n, kX);
  if (w < 0 || !g.tensors[static_cast<size_t>(w)].is_constant()) return "weights are not constant";
  if (x < 0 || g.tensors[static_cast<size_t>(x)].shape.rank != 4) return "input is not NCHW";
  const int32_t b = input_at(n, kB);
  if (b >= 0 && !g.tensors[static_cast<size_t>(b)].is_constant()) return "bias is not constant";
  return "";
}

std::vector<int32_t> tensors_needing_ranges(const Graph& g, const std::set<std::string>& keep_fp32,
                                            bool int8_attention) {
  std::vector<int32_t> out;
  auto add = [&](int32_t t) {
    if (t >= 0 && std::find(out.begin(), out.end(), t) == out.end()) out.push_back(t);
  };
  const std::vector<int> readers = count_readers(g);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (!quantizable(g, n, keep_fp32, int8_attention)) continue;
    if (n.op == OpType::kAttention) {
      add(input_at(n, kAttnQ));
      add(input_at(n, kAttnK));
      continue;
    }
    add(input_at(n, kX));
    if (n.op == OpType::kResizeConv) continue;  // float residual and output
    if (is_linear(n)) {
      add(match_linear(g, i, readers).y);  // after the fused bias Add, if any
    } else {
      add(input_at(n, kResidual));
      add(n.outputs[0]);
    }
  }
  return out;
}

std::vector<std::string> quantizable_nodes(const Graph& g, const std::set<std::string>& keep_fp32,
                                           bool int8_attention) {
  std::vector<std::string> out;
  for (const Node& n : g.nodes)
    if (quantizable(g, n, keep_fp32, int8_attention)) out.push_back(n.name);
  return out;
}

Expected<Graph> quantize_graph(const Graph& g, const std::map<int32_t, QuantParams>& ranges,
                               const QuantizeOptions& options, QuantizeSummary* summary) {
  QuantizeSummary sum;
  Graph q = g;  // tensor indices of g stay valid in q; new tensors are appended
  q.nodes.clear();
  std::map<int32_t, int32_t> same_params;  // tensor -> the tensor whose parameters it uses
  auto params = [&](int32_t t) -> Expected<QuantParams> {
    if (auto alias = same_params.find(t); alias != same_params.end()) t = alias->second;
    auto it = ranges.find(t);
    if (it == ranges.end())
      return InvalidArgument("no calibration range for tensor '" + g.tensors[static_cast<size_t>(t)].name + "'");
    return it->second;
  };

  // Which outputs do quantized consumers read as uint8, and which does
  // anything else read as float?
  std::set<std::string> keep = options.keep_fp32;
  keep.insert(options.sensitive.begin(), options.sensitive.end());
  std::vector<char> quant(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) quant[i] = quantizable(g, g.nodes[i], keep, options.int8_attention);
  // Linear layers: their bias Add (if fused) disappears into the QLinear.
  const std::vector<int> readers = count_readers(g);
  std::vector<LinearMatch> linear(g.nodes.size());
  std::vector<char> absorbed(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (!quant[i] || !is_linear(g.nodes[i])) continue;
    linear[i] = match_linear(g, i, readers);
    if (linear[i].fused_add >= 0) absorbed[static_cast<size_t>(linear[i].fused_add)] = 1;
  }
  std::vector<char> read_u8(g.tensors.size(), 0), read_f32(g.tensors.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (absorbed[i]) continue;
    for (size_t k = 0; k < n.inputs.size(); ++k) {
      const int32_t t = n.inputs[k];
      if (t < 0) continue;
      const bool u8_slot = n.op != OpType::kAttention &&
                           (static_cast<int>(k) == kX || (!is_linear(n) && static_cast<int>(k) == kResidual));
      (quant[i] && u8_slot ? read_u8 : read_f32)[static_cast<size_t>(t)] = 1;
    }
  }
  for (int32_t t : g.outputs) read_f32[static_cast<size_t>(t)] = 1;

  // A MaxPool between INT8 layers (the ResNet stem's) runs on the levels:
  // max commutes with the monotonic quantization, so pooling uint8 and
  // pooling floats then quantizing agree when both use one set of
  // parameters, the input's (its range holds the output's). The QConv before
  // it then writes uint8 and no float tensor exists on either side.
  std::vector<char> u8_pool(g.nodes.size(), 0);
  std::vector<int> producer(g.tensors.size(), -1);
  for (size_t i = 0; i < g.nodes.size(); ++i)
    for (int32_t o : g.nodes[i].outputs) producer[static_cast<size_t>(o)] = static_cast<int>(i);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (n.op != OpType::kMaxPool || n.inputs.size() != 1 || n.outputs.size() != 1 || n.inputs[0] < 0) continue;
    const int32_t x = n.inputs[0], z = n.outputs[0];
    const int px = producer[static_cast<size_t>(x)];
    if (px < 0 || !quant[static_cast<size_t>(px)] || g.nodes[static_cast<size_t>(px)].op != OpType::kConv) continue;
    if (readers[static_cast<size_t>(x)] != 1 || !read_u8[static_cast<size_t>(z)] || read_f32[static_cast<size_t>(z)])
      continue;
    if (!ranges.count(x)) continue;
    u8_pool[i] = 1;
    read_u8[static_cast<size_t>(x)] = 1;
    read_f32[static_cast<size_t>(x)] = 0;  // the MaxPool was its only reader
    same_params[z] = x;
  }

  std::vector<int32_t> u8_of(g.tensors.size(), -1);  // the uint8 twin of a tensor, once made
  auto scalar = [&](const std::string& name, DType dt, const void* v) { return q.add_constant(name, dt, Shape{}, v); };

  // The uint8 version of FP32 tensor t, quantizing it here if needed.
  auto u8_input = [&](int32_t t) -> Expected<int32_t> {
    if (u8_of[static_cast<size_t>(t)] >= 0) return u8_of[static_cast<size_t>(t)];
    SYNET_ASSIGN_OR_RETURN(QuantParams p, params(t));
    const TensorInfo& src = g.tensors[static_cast<size_t>(t)];
    const uint8_t zp = static_cast<uint8_t>(p.zero_point);
    const int32_t s = scalar(src.name + "_scale", DType::kFloat32, &p.scale);
    const int32_t z = scalar(src.name + "_zero_point", DType::kUint8, &zp);
    const int32_t out = q.add_tensor(src.name + "_u8", DType::kUint8, src.shape, TensorKind::kIntermediate);
    Node qn;
    qn.name = src.name + "_quantize";
    qn.op = OpType::kQuantizeLinear;
    qn.inputs = {t, s, z};
    qn.outputs = {out};
    q.nodes.push_back(std::move(qn));
    ++sum.quantize_nodes;
    u8_of[static_cast<size_t>(t)] = out;
    return out;
  };

  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const Node& n = g.nodes[i];
    if (absorbed[i]) continue;
    if (u8_pool[i]) {
      const TensorInfo& zt = g.tensors[static_cast<size_t>(n.outputs[0])];
      Node pool = n;
      pool.inputs = {u8_of[static_cast<size_t>(n.inputs[0])]};
      pool.outputs = {q.add_tensor(zt.name + "_u8", DType::kUint8, zt.shape, TensorKind::kIntermediate)};
      u8_of[static_cast<size_t>(n.outputs[0])] = pool.outputs[0];
      q.nodes.push_back(std::move(pool));
      continue;
    }
    if (quant[i] && n.op == OpType::kAttention) {
      // Q uint8 with its zero point, K int8 symmetric over the same range.
      SYNET_ASSIGN_OR_RETURN(QuantParams pq, params(input_at(n, kAttnQ)));
      SYNET_ASSIGN_OR_RETURN(QuantParams pk, params(input_at(n, kAttnK)));
      Node a = n;
      a.set_attr_float("q_scale", pq.scale);
      a.set_attr_int("q_zero_point", pq.zero_point);
      a.set_attr_float("k_scale", symmetric_scale(pk));
      q.nodes.push_back(std::move(a));
      ++sum.quantized_attention;
      continue;
    }
    if (quant[i] && n.op == OpType::kResizeConv) {
      // uint8 X, int8 weights per output channel; scale[o] = w_scale[o] · x_scale
      // turns the int32 sums into the float Q the sampling reads.
      const int32_t x = input_at(n, kX);
      SYNET_ASSIGN_OR_RETURN(QuantParams px, params(x));
      SYNET_ASSIGN_OR_RETURN(int32_t xq, u8_input(x));
      const TensorInfo& w = g.tensors[static_cast<size_t>(n.inputs[kW])];
      std::vector<int8_t> wq;
      std::vector<float> ws;
      quantize_weights(std::span<const float>(w.as<float>(), static_cast<size_t>(w.shape.numel())), w.shape[0], &wq,
                       &ws);
      for (float& v : ws) v *= px.scale;
      Node rc = n;
      rc.inputs = {xq, q.add_constant(n.name + "_w_int8", DType::kInt8, w.shape, wq.data()), input_at(n, 2),
                   q.add_constant(n.name + "_requant_scale", DType::kFloat32, Shape{w.shape[0]}, ws.data())};
      rc.set_attr_int("x_zero_point", px.zero_point);
      q.nodes.push_back(std::move(rc));
      ++sum.quantized_resize_conv;
      continue;
    }
    if (!quant[i]) {
      if (n.op == OpType::kAttention && options.int8_attention) {
        const std::string why = options.keep_fp32.count(n.name) ? "kept in FP32 by request"
                                                                 : "sensitive (mixed precision)";
        sum.fp32_attention.push_back(n.name + ": " + why);
      }
      if (n.op == OpType::kConv || is_linear(n)) {
        const std::string why = options.keep_fp32.count(n.name)   ? "kept in FP32 by request"
                                : options.sensitive.count(n.name) ? "sensitive (mixed precision)"
                                : is_linear(n)                    ? linear_fp32_reason(g, n)
                                                                  : conv_fp32_reason(g, n);
        (is_linear(n) ? sum.fp32_linear : sum.fp32).push_back(n.name + ": " + why);
      }
      q.nodes.push_back(n);
      continue;
    }
    // What both forms share: input, output, weights as [m, per-row] floats,
    // bias; a Conv adds its window, residual and activation.
    const bool lin = is_linear(n);
    const LinearMatch& lm = linear[i];
    const int32_t x = input_at(n, kX), y = lin ? lm.y : n.outputs[0];
    const int32_t res = lin ? -1 : input_at(n, kResidual), bias = lin ? lm.bias : input_at(n, kB);
    SYNET_ASSIGN_OR_RETURN(QuantParams px, params(x));
    SYNET_ASSIGN_OR_RETURN(QuantParams py, params(y));
    SYNET_ASSIGN_OR_RETURN(int32_t xq, u8_input(x));
    int32_t rq = -1;
    QuantParams pr;
    if (res >= 0) {
      SYNET_ASSIGN_OR_RETURN(pr, params(res));
      SYNET_ASSIGN_OR_RETURN(rq, u8_input(res));
    }
    const TensorInfo& w = g.tensors[static_cast<size_t>(n.inputs[kW])];
    std::vector<float> w_fk;
    if (lin) w_fk = linear_weights_fk(g, n, lm);
    const int64_t m = lin ? lm.features : w.shape[0];
    const std::span<const float> wf = lin ? std::span<const float>(w_fk)
                                          : std::span<const float>(w.as<float>(), static_cast<size_t>(w.shape.numel()));
    std::vector<int8_t> wq;
    std::vector<float> ws;
    quantize_weights(wf, m, &wq, &ws);
    const std::string act = lin ? "" : n.attr_string("activation", "");
    const bool relu = act == "relu", clip = act == "clip";
    // Float output when nothing quantized reads y (one op less than u8 +
    // Dequantize); the float epilogue knows ReLU but not Clip.
    const bool float_out = !read_u8[static_cast<size_t>(y)] && res < 0 && !clip;
    std::vector<float> scale(static_cast<size_t>(m)), b(static_cast<size_t>(m), 0.f);
    const float* bsrc = bias >= 0 ? g.tensors[static_cast<size_t>(bias)].as<float>() : nullptr;
    for (int64_t r = 0; r < m; ++r) {
      const float s = ws[static_cast<size_t>(r)] * px.scale;
      scale[static_cast<size_t>(r)] = float_out ? s : s / py.scale;
      if (bsrc) b[static_cast<size_t>(r)] = float_out ? bsrc[r] : bsrc[r] / py.scale;
    }
    Node qc;
    qc.name = n.name;
    qc.op = lin ? OpType::kQLinear : OpType::kQConv;
    if (!lin)
      for (const char* a : {"auto_pad", "dilations", "group", "kernel_shape", "pads", "strides"})
        if (const Attribute* at = n.find_attr(a)) qc.attrs.push_back(*at);
    qc.set_attr_int("x_zero_point", px.zero_point);
    const Shape w_shape = lin ? Shape{lm.features, lm.k} : w.shape;
    const int32_t wt = q.add_constant(n.name + "_w_int8", DType::kInt8, w_shape, wq.data());
    const int32_t st = q.add_constant(n.name + "_requant_scale", DType::kFloat32, Shape{m}, scale.data());
    const int32_t bt = bsrc ? q.add_constant(n.name + "_requant_bias", DType::kFloat32, Shape{m}, b.data()) : -1;
    qc.inputs = {xq, wt, st, bt};
    if (float_out) {
      qc.set_attr_string("output", "float32");
      if (relu) qc.set_attr_int("relu", 1);
      qc.outputs = {y};
    } else {
      qc.set_attr_int("y_zero_point", py.zero_point);
      if (relu) qc.set_attr_int("y_min", py.zero_point);
      if (clip) {
        // Clip(lo, hi) (ReLU6) is the output clamp at the nearest levels.
        auto level = [&](float v, float fallback) {
          if (!std::isfinite(v)) return fallback;
          return std::clamp(std::nearbyint(v / py.scale) + static_cast<float>(py.zero_point), 0.f, 255.f);
        };
        const float lo = level(n.attr_float("clip_min", -INFINITY), 0.f);
        const float hi = std::max(lo, level(n.attr_float("clip_max", INFINITY), 255.f));
        qc.set_attr_int("y_min", static_cast<int64_t>(lo));
        qc.set_attr_int("y_max", static_cast<int64_t>(hi));
      }
      if (rq >= 0) {
        qc.inputs.push_back(rq);
        qc.set_attr_int("residual_zero_point", pr.zero_point);
        qc.set_attr_float("residual_scale", pr.scale / py.scale);
      }
      const TensorInfo& yt = g.tensors[static_cast<size_t>(y)];
      const int32_t yq = q.add_tensor(yt.name + "_u8", DType::kUint8, yt.shape, TensorKind::kIntermediate);
      u8_of[static_cast<size_t>(y)] = yq;
      qc.outputs = {yq};
    }
    if (qc.inputs.back() == -1) qc.inputs.pop_back();
    q.nodes.push_back(std::move(qc));
    ++(lin ? sum.quantized_linear : sum.quantized);
    if (!float_out && read_f32[static_cast<size_t>(y)]) {
      const uint8_t zp = static_cast<uint8_t>(py.zero_point);
      const std::string& yn = g.tensors[static_cast<size_t>(y)].name;
      Node dq;
      dq.name = yn + "_dequantize";
      dq.op = OpType::kDequantizeLinear;
      dq.inputs = {u8_of[static_cast<size_t>(y)], scalar(yn + "_scale", DType::kFloat32, &py.scale),
                   scalar(yn + "_zero_point", DType::kUint8, &zp)};
      dq.outputs = {y};
      q.nodes.push_back(std::move(dq));
      ++sum.dequantize_nodes;
    }
  }
  // Each Concat rewritten trades one QuantizeLinear for one per input.
  const size_t nodes_before = q.nodes.size();
  quantize_before_concat(q);
  sum.quantize_nodes += static_cast<int>(q.nodes.size() - nodes_before);
  SYNET_RETURN_IF_ERROR(eliminate_dead_code(q));
  SYNET_RETURN_IF_ERROR(check_graph(q).with_context("the quantized graph is invalid (a SyNeT-RT bug): "));
  if (summary) *summary = std::move(sum);
  return q;
}

}  // namespace synet::calib
