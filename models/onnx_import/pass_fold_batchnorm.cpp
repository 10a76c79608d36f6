#include <cmath>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

// Conv -> BatchNormalization where the Conv result feeds only the BN and all
// parameters are float32 constants of the right size.
bool can_fold(const Graph& g, const TensorUses& uses, const Node& bn, int32_t* conv_index) {
  if (bn.inputs.size() != 5 || bn.outputs.size() != 1 || bn.attr_int("training_mode", 0) != 0) return false;
  const int32_t x = bn.inputs[0];
  if (x < 0 || uses.sole_consumer(x) < 0) return false;
  const int32_t p = uses.producer[static_cast<size_t>(x)];
  if (p < 0) return false;
  const Node& conv = g.nodes[static_cast<size_t>(p)];
  if (conv.op != OpType::kConv || conv.outputs.size() != 1 || conv.inputs.size() < 2 || conv.inputs.size() > 3 ||
      conv.find_attr("activation") != nullptr)
    return false;
  const int32_t w = conv.inputs[1];
  if (!is_const_f32(g, w) || tensor(g, w).shape.rank < 3) return false;
  const int64_t m = tensor(g, w).shape[0];
  if (conv.inputs.size() == 3 && conv.inputs[2] >= 0 &&
      (!is_const_f32(g, conv.inputs[2]) || tensor(g, conv.inputs[2]).shape.numel() != m))
    return false;
  for (size_t k = 1; k < 5; ++k)
    if (!is_const_f32(g, bn.inputs[k]) || tensor(g, bn.inputs[k]).shape.numel() != m) return false;
  *conv_index = p;
  return true;
}

}  // namespace

Status fold_batchnorm(Graph& g) {
  std::vector<uint8_t> remove(g.nodes.size(), 0);
  TensorUses uses = compute_uses(g);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    if (g.nodes[i].op != OpType::kBatchNormalization) continue;
    int32_t ci = -1;
    if (!can_fold(g, uses, g.nodes[i], &ci)) continue;
    Node& bn = g.nodes[i];
    Node& conv = g.nodes[static_cast<size_t>(ci)];
    const TensorInfo& w = tensor(g, conv.inputs[1]);
    const int64_t m = w.shape[0];
    const int64_t per_out = w.shape.numel() / std::max<int64_t>(m, 1);
    const bool has_bias = conv.inputs.size() == 3 && conv.inputs[2] >= 0;
    const float* scale = tensor(g, bn.inputs[1]).as<float>();
    const float* beta = tensor(g, bn.inputs[2]).as<float>();
    const float* mean = tensor(g, bn.inputs[3]).as<float>();
    const float* var = tensor(g, bn.inputs[4]).as<float>();
    const double eps = bn.attr_float("epsilon", 1e-5f);
    const float* wd = w.as<float>();
    const float* bd = has_bias ? tensor(g, conv.inputs[2]).as<float>() : nullptr;

    std::vector<float> new_w(static_cast<size_t>(w.shape.numel()));
    std::vector<float> new_b(static_cast<size_t>(m));
    for (int64_t o = 0; o < m; ++o) {
      const double s = static_cast<double>(scale[o]) / std::sqrt(static_cast<double>(var[o]) + eps);
      for (int64_t k = 0; k < per_out; ++k)
        new_w[static_cast<size_t>(o * per_out + k)] = static_cast<float>(wd[o * per_out + k] * s);
      const double b = bd ? bd[o] : 0.0;
      new_b[static_cast<size_t>(o)] = static_cast<float>((b - mean[o]) * s + beta[o]);
    }
    const Shape w_shape = w.shape;
    const std::string w_name = unique_tensor_name(g, w.name + "_bnfold");
    const std::string b_name = unique_tensor_name(g, conv.name + ".bias_bnfold");
    // add_constant may reallocate g.tensors: no TensorInfo references past here.
    int32_t nw = g.add_constant(w_name, DType::kFloat32, w_shape, new_w.data());
    int32_t nb = g.add_constant(b_name, DType::kFloat32, Shape{m}, new_b.data());
    conv.inputs.resize(3);
    conv.inputs[1] = nw;
    conv.inputs[2] = nb;
    conv.outputs[0] = bn.outputs[0];
    bn.inputs.clear();
    bn.outputs.clear();
    remove[i] = 1;
    uses = compute_uses(g);
  }
  erase_nodes(g, remove);
  return {};
}

}  // namespace synet
