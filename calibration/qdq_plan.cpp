#include "qdq_plan.h"

namespace synet::calib {

namespace {

constexpr int kX = 0, kW = 1, kB = 2, kResidual = 3;

int32_t input_at(const Node& n, int i) { return static_cast<size_t>(i) < n.inputs.size() ? n.inputs[i] : -1; }

const Node* find_conv(const Graph& g, const std::string& name) {
  for (const Node& n : g.nodes)
    if (n.op == OpType::kConv && n.name == name) return &n;
  return nullptr;
}

// The INT8 graph's nodes that are quantized compute (not Q/DQ at the edges).
bool is_int8_compute(const Node& n) { return n.op == OpType::kQConv || n.op == OpType::kQLinear; }

}  // namespace

std::vector<std::string> qdq_residual_convs(const Graph& fp32, const Graph& int8) {
  std::vector<std::string> out;
  for (const Node& q : int8.nodes) {
    if (q.op != OpType::kQConv) continue;
    const Node* c = find_conv(fp32, q.name);
    if (c != nullptr && input_at(*c, kResidual) >= 0) out.push_back(q.name);
  }
  return out;
}

Expected<std::vector<QdqConv>> plan_qdq_convs(const Graph& fp32, const Graph& int8,
                                              const std::map<int32_t, QuantParams>& ranges,
                                              const std::map<std::string, QuantParams>& conv_out,
                                              std::vector<std::string>* skipped) {
  // A MaxPool our graph runs on uint8 quantizes its output with its input's
  // parameters (graph_quantizer.cpp); the QDQ model must round there alike.
  std::map<int32_t, QuantParams> shared = ranges;
  for (const Node& p : int8.nodes) {
    if (p.op != OpType::kMaxPool || p.inputs.empty() || int8.tensors[static_cast<size_t>(p.inputs[0])].dtype != DType::kUint8)
      continue;
    for (const Node& f : fp32.nodes)
      if (f.op == OpType::kMaxPool && f.name == p.name && !f.inputs.empty() && shared.count(f.inputs[0]))
        shared[f.outputs[0]] = shared[f.inputs[0]];
  }
  auto range = [&](int32_t t, const std::string& conv) -> Expected<QuantParams> {
    auto it = shared.find(t);
    if (t < 0 || it == shared.end())
      return InvalidArgument("QDQ export: no calibration range for a tensor of Conv '" + conv + "'");
    return it->second;
  };
  std::vector<QdqConv> out;
  for (const Node& q : int8.nodes) {
    if (!is_int8_compute(q)) continue;
    if (q.op != OpType::kQConv) {
      if (skipped) skipped->push_back(q.name);
      continue;
    }
    const Node* c = find_conv(fp32, q.name);
    if (c == nullptr) return InvalidArgument("QDQ export: QConv '" + q.name + "' has no Conv in the FP32 graph");
    QdqConv e;
    e.node = c->name;
    e.activation = c->attr_string("activation", "");
    const TensorInfo& w = fp32.tensors[static_cast<size_t>(c->inputs[kW])];
    e.w_shape = w.shape;
    e.weights.assign(w.as<float>(), w.as<float>() + w.shape.numel());
    if (const int32_t b = input_at(*c, kB); b >= 0) {
      const TensorInfo& bt = fp32.tensors[static_cast<size_t>(b)];
      e.bias.assign(bt.as<float>(), bt.as<float>() + bt.shape.numel());
    }
    SYNET_ASSIGN_OR_RETURN(e.x, range(input_at(*c, kX), e.node));
    SYNET_ASSIGN_OR_RETURN(e.y, range(c->outputs[0], e.node));
    e.y_float = q.attr_string("output", "") == "float32";
    if (const int32_t r = input_at(*c, kResidual); r >= 0) {
      e.residual = true;
      SYNET_ASSIGN_OR_RETURN(e.r, range(r, e.node));
      auto it = conv_out.find(e.node);
      if (it == conv_out.end())
        return InvalidArgument("QDQ export: no range for the output of Conv '" + e.node + "' before its residual Add");
      e.conv_out = it->second;
    }
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace synet::calib
