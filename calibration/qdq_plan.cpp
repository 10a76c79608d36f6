#include "qdq_plan.h"

#include <functional>

#include "linear_match.h"

namespace synet::calib {

namespace {

constexpr int kX = 0, kW = 1, kB = 2, kResidual = 3;

int32_t input_at(const Node& n, int i) { return static_cast<size_t>(i) < n.inputs.size() ? n.inputs[i] : -1; }

const Node* find_conv(const Graph& g, const std::string& name) {
  for (const Node& n : g.nodes)
    if (n.op == OpType::kConv && n.name == name) return &n;
  return nullptr;
}

// Index of the MatMul / Gemm named `name` (-1: none): match_linear wants it.
int find_linear(const Graph& g, const std::string& name) {
  for (size_t i = 0; i < g.nodes.size(); ++i)
    if ((g.nodes[i].op == OpType::kMatMul || g.nodes[i].op == OpType::kGemm) && g.nodes[i].name == name)
      return static_cast<int>(i);
  return -1;
}

std::vector<float> constant_floats(const Graph& g, int32_t t) {
  const TensorInfo& c = g.tensors[static_cast<size_t>(t)];
  return std::vector<float>(c.as<float>(), c.as<float>() + c.shape.numel());
}

// The residual a Conv had before pass_fuse_resize_conv put a ResizeConv chain
// there (-1: none), and whether it did.
int32_t residual_before_split(const Graph& g, const Node& conv, bool* split) {
  int32_t r = input_at(conv, kResidual);
  *split = false;
  while (r >= 0) {
    const Node* p = nullptr;
    for (const Node& n : g.nodes)
      if (!n.outputs.empty() && n.outputs[0] == r) p = &n;
    if (p == nullptr || p->op != OpType::kResizeConv) break;
    *split = true;
    r = input_at(*p, 2);
  }
  return r;
}

// The calibrated parameters of a tensor of `fp32`, by index.
using RangeOf = std::function<Expected<QuantParams>(int32_t t, const std::string& node)>;

Expected<QdqConv> plan_conv(const Graph& fp32, const Node& q, const RangeOf& range,
                            const std::map<std::string, QuantParams>& conv_out,
                            const std::map<std::string, QdqSplitConv>& split) {
  const Node* c = find_conv(fp32, q.name);
  if (c == nullptr) return InvalidArgument("QDQ export: QConv '" + q.name + "' has no Conv in the FP32 graph");
  QdqConv e;
  e.node = c->name;
  e.activation = c->attr_string("activation", "");
  const TensorInfo& w = fp32.tensors[static_cast<size_t>(c->inputs[kW])];
  e.w_shape = w.shape;
  e.weights = constant_floats(fp32, c->inputs[kW]);
  if (const int32_t b = input_at(*c, kB); b >= 0) e.bias = constant_floats(fp32, b);
  SYNET_ASSIGN_OR_RETURN(e.y, range(c->outputs[0], e.node));
  e.y_float = q.attr_string("output", "") == "float32";
  bool was_split = false;
  const int32_t r = residual_before_split(fp32, *c, &was_split);
  if (was_split) {
    auto it = split.find(e.node);
    if (it == split.end())
      return InvalidArgument("QDQ export: no unfused weights and input range for the split Conv '" + e.node + "'");
    e.w_shape = it->second.w_shape;
    e.weights = it->second.weights;
    e.bias = it->second.bias;
    e.x = it->second.x;
  } else {
    SYNET_ASSIGN_OR_RETURN(e.x, range(input_at(*c, kX), e.node));
  }
  if (r >= 0) {
    e.residual = true;
    SYNET_ASSIGN_OR_RETURN(e.r, range(r, e.node));
    auto it = conv_out.find(e.node);
    if (it == conv_out.end())
      return InvalidArgument("QDQ export: no range for the output of Conv '" + e.node + "' before its residual Add");
    e.conv_out = it->second;
  }
  return e;
}

// The same match_linear / linear_weights_fk graph_quantizer runs on the same
// graph: same rows, same bias, same input and output tensors.
Expected<QdqLinear> plan_linear(const Graph& fp32, const Node& q, const RangeOf& range,
                                const std::vector<int>& readers) {
  const int i = find_linear(fp32, q.name);
  if (i < 0) return InvalidArgument("QDQ export: QLinear '" + q.name + "' has no MatMul or Gemm in the FP32 graph");
  const Node& n = fp32.nodes[static_cast<size_t>(i)];
  const LinearMatch m = match_linear(fp32, static_cast<size_t>(i), readers);
  QdqLinear e;
  e.node = n.name;
  e.gemm = n.op == OpType::kGemm;
  e.trans_b = e.gemm && n.attr_int("transB", 0) != 0;
  e.k = m.k;
  e.features = m.features;
  e.weights = linear_weights_fk(fp32, n, m);
  if (m.bias >= 0) e.bias = constant_floats(fp32, m.bias);
  // The ONNX file keeps MatMul + Add whether our graph fused the Add into
  // the QLinear here or the importer already into the MatMul.
  e.bias_add = n.op == OpType::kMatMul && m.bias >= 0;
  SYNET_ASSIGN_OR_RETURN(e.x, range(m.x, e.node));
  SYNET_ASSIGN_OR_RETURN(e.y, range(m.y, e.node));
  e.y_float = q.attr_string("output", "") == "float32";
  return e;
}

}  // namespace

std::vector<std::string> qdq_residual_convs(const Graph& fp32, const Graph& int8) {
  std::vector<std::string> out;
  for (const Node& q : int8.nodes) {
    if (q.op != OpType::kQConv) continue;
    const Node* c = find_conv(fp32, q.name);
    bool split = false;
    if (c != nullptr && residual_before_split(fp32, *c, &split) >= 0) out.push_back(q.name);
  }
  return out;
}

std::vector<std::string> split_convs(const Graph& fp32) {
  std::vector<std::string> out;
  for (const Node& c : fp32.nodes) {
    bool split = false;
    if (c.op == OpType::kConv) residual_before_split(fp32, c, &split);
    if (split) out.push_back(c.name);
  }
  return out;
}

std::vector<std::string> qdq_split_convs(const Graph& fp32, const Graph& int8) {
  std::vector<std::string> out;
  for (const Node& q : int8.nodes) {
    if (q.op != OpType::kQConv) continue;
    const Node* c = find_conv(fp32, q.name);
    bool split = false;
    if (c != nullptr) residual_before_split(fp32, *c, &split);
    if (split) out.push_back(q.name);
  }
  return out;
}

Expected<QdqPlan> plan_qdq(const Graph& fp32, const Graph& int8, const std::map<int32_t, QuantParams>& ranges,
                           const std::map<std::string, QuantParams>& conv_out,
                           const std::map<std::string, QdqSplitConv>& split) {
  // A MaxPool our graph runs on uint8 quantizes its output with its input's
  // parameters (graph_quantizer.cpp); the QDQ model must round there alike.
  std::map<int32_t, QuantParams> shared = ranges;
  for (const Node& p : int8.nodes) {
    if (p.op != OpType::kMaxPool || p.inputs.empty() ||
        int8.tensors[static_cast<size_t>(p.inputs[0])].dtype != DType::kUint8)
      continue;
    for (const Node& f : fp32.nodes)
      if (f.op == OpType::kMaxPool && f.name == p.name && !f.inputs.empty() && shared.count(f.inputs[0]))
        shared[f.outputs[0]] = shared[f.inputs[0]];
  }
  const RangeOf range = [&](int32_t t, const std::string& node) -> Expected<QuantParams> {
    auto it = shared.find(t);
    if (t < 0 || it == shared.end())
      return InvalidArgument("QDQ export: no calibration range for a tensor of node '" + node + "'");
    return it->second;
  };
  const std::vector<int> readers = count_readers(fp32);
  QdqPlan plan;
  for (const Node& q : int8.nodes) {
    if (q.op == OpType::kQConv) {
      SYNET_ASSIGN_OR_RETURN(QdqConv c, plan_conv(fp32, q, range, conv_out, split));
      plan.convs.push_back(std::move(c));
    } else if (q.op == OpType::kQLinear) {
      SYNET_ASSIGN_OR_RETURN(QdqLinear l, plan_linear(fp32, q, range, readers));
      plan.linears.push_back(std::move(l));
    } else if (q.op == OpType::kAttention && q.find_attr("q_scale") != nullptr) {
      plan.float_in_qdq.push_back(q.name);
    }
  }
  return plan;
}

}  // namespace synet::calib
