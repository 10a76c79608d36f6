#include <limits>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

// Clip's bounds: inputs (opset >= 11) or attributes (older); both must be
// known at import time to become Conv attributes.
bool clip_bounds(const Graph& g, const Node& clip, float* lo, float* hi) {
  *lo = clip.attr_float("min", std::numeric_limits<float>::lowest());
  *hi = clip.attr_float("max", std::numeric_limits<float>::max());
  double v = 0;
  if (clip.inputs.size() > 1 && clip.inputs[1] >= 0) {
    if (!constant_scalar(g, clip.inputs[1], &v)) return false;
    *lo = static_cast<float>(v);
  }
  if (clip.inputs.size() > 2 && clip.inputs[2] >= 0) {
    if (!constant_scalar(g, clip.inputs[2], &v)) return false;
    *hi = static_cast<float>(v);
  }
  return true;
}

// Tries to grow a fusion from the Conv at `ci`; true if the graph changed.
bool fuse_at(Graph& g, size_t ci, std::vector<uint8_t>& remove) {
  const TensorUses uses = compute_uses(g);
  Node& conv = g.nodes[ci];
  if (conv.outputs.size() != 1 || conv.inputs.size() < 2 || conv.inputs.size() > 3 ||
      conv.find_attr("activation") != nullptr)
    return false;
  int32_t cur = conv.outputs[0];
  if (tensor(g, cur).dtype != DType::kFloat32) return false;
  int32_t residual = -1;
  std::vector<int32_t> absorbed;  // node indices replaced by the fused Conv

  int32_t k = uses.sole_consumer(cur);
  if (k >= 0 && g.nodes[static_cast<size_t>(k)].op == OpType::kAdd) {
    const Node& add = g.nodes[static_cast<size_t>(k)];
    if (add.inputs.size() == 2 && add.outputs.size() == 1) {
      int32_t other = add.inputs[0] == cur ? add.inputs[1] : add.inputs[0];
      // `cur` has a single use, so `other` cannot depend on it; it only
      // needs the same shape (no broadcasting in the fused kernel).
      if (other >= 0 && other != cur && tensor(g, other).shape == tensor(g, cur).shape &&
          tensor(g, other).dtype == DType::kFloat32) {
        residual = other;
        absorbed.push_back(k);
        cur = add.outputs[0];
        k = uses.sole_consumer(cur);
      }
    }
  }
  std::string activation;
  float lo = 0, hi = 0;
  if (k >= 0) {
    const Node& act = g.nodes[static_cast<size_t>(k)];
    if (act.outputs.size() == 1 && !act.inputs.empty() && act.inputs[0] == cur) {
      if (act.op == OpType::kRelu) activation = "relu";
      if (act.op == OpType::kHardSwish) activation = "hardswish";
      if (act.op == OpType::kClip && clip_bounds(g, act, &lo, &hi)) activation = "clip";
      if (!activation.empty()) {
        absorbed.push_back(k);
        cur = act.outputs[0];
      }
    }
  }
  if (absorbed.empty()) return false;

  Node fused = conv;
  if (residual >= 0) {
    fused.inputs.resize(4, -1);
    fused.inputs[3] = residual;
  }
  if (!activation.empty()) fused.set_attr_string("activation", activation);
  if (activation == "clip") {
    fused.set_attr_float("clip_min", lo);
    fused.set_attr_float("clip_max", hi);
  }
  fused.outputs[0] = cur;
  // The fused node sits where the last absorbed node was: the residual's
  // producer may come after the Conv in the original order.
  const int32_t last = absorbed.back();
  absorbed.push_back(static_cast<int32_t>(ci));
  replace_matched(g, absorbed, last, std::move(fused), remove);
  return true;
}

}  // namespace

Status fuse_conv_activation(Graph& g) {
  fuse_from_each(g, OpType::kConv, fuse_at);
  return {};
}

}  // namespace synet
