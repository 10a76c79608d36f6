// PyTorch (opset 13..16) exports nn.LayerNorm as
//   m = ReduceMean(x, axes=[-1]); d = Sub(x, m); v = ReduceMean(Pow(d, 2), axes=[-1])
//   y = Div(d, Sqrt(Add(v, eps))) [* gamma] [+ beta]
#include <algorithm>
#include <cmath>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

bool is_last_axis_mean(const Graph& g, const Node& n) {
  if (n.op != OpType::kReduceMean || n.inputs.size() != 1 || n.outputs.size() != 1) return false;
  if (n.attr_int("keepdims", 1) != 1) return false;
  std::vector<int64_t> axes = n.attr_ints("axes");
  const int rank = tensor(g, n.inputs[0]).shape.rank;
  return axes.size() == 1 && (axes[0] == -1 || axes[0] == rank - 1);
}

// The node that alone reads `t`, if it has op `op`.
const Node* next(const Graph& g, const TensorUses& u, int32_t t, OpType op, int32_t* index) {
  int32_t k = u.sole_consumer(t);
  if (k < 0 || g.nodes[static_cast<size_t>(k)].op != op) return nullptr;
  *index = k;
  return &g.nodes[static_cast<size_t>(k)];
}

// For a binary node reading `t`, the other operand (-1 if it reads `t` twice).
int32_t other_operand(const Node& n, int32_t t) {
  if (n.inputs.size() != 2 || n.outputs.size() != 1) return -1;
  if (n.inputs[0] == t && n.inputs[1] != t) return n.inputs[1];
  if (n.inputs[1] == t && n.inputs[0] != t) return n.inputs[0];
  return -1;
}

// A float32 constant holding exactly `c` values laid out along the last axis.
bool per_channel_const(const Graph& g, int32_t t, int64_t c) {
  return is_const_f32(g, t) && tensor(g, t).shape.numel() == c &&
         (tensor(g, t).shape.rank == 0 || tensor(g, t).shape[tensor(g, t).shape.rank - 1] == c);
}

bool fuse_at(Graph& g, size_t ri, std::vector<uint8_t>& remove) {
  const TensorUses u = compute_uses(g);
  const Node& mean1 = g.nodes[ri];
  if (!is_last_axis_mean(g, mean1) || tensor(g, mean1.inputs[0]).dtype != DType::kFloat32) return false;
  const int32_t x = mean1.inputs[0];
  const Shape xs = tensor(g, x).shape;
  if (xs.rank == 0) return false;
  const int64_t c = xs[xs.rank - 1];
  std::vector<int32_t> chain{static_cast<int32_t>(ri)};
  int32_t k = -1;

  const Node* sub = next(g, u, mean1.outputs[0], OpType::kSub, &k);
  if (!sub || sub->inputs.size() != 2 || sub->inputs[0] != x || sub->inputs[1] != mean1.outputs[0]) return false;
  chain.push_back(k);
  const int32_t d = sub->outputs[0];
  const auto& dc = u.consumers[static_cast<size_t>(d)];
  if (dc.size() != 2 || u.is_graph_output[static_cast<size_t>(d)]) return false;
  const Node* pw = nullptr;
  const Node* div = nullptr;
  int32_t pw_i = -1, div_i = -1;
  for (int32_t n : dc) {
    const Node& cand = g.nodes[static_cast<size_t>(n)];
    if (cand.op == OpType::kPow) pw = &cand, pw_i = n;
    if (cand.op == OpType::kDiv) div = &cand, div_i = n;
  }
  double v = 0;
  if (!pw || !div || pw->inputs.size() != 2 || pw->inputs[0] != d || !constant_scalar(g, pw->inputs[1], &v) ||
      v != 2.0)
    return false;
  chain.push_back(pw_i);
  const Node* mean2 = next(g, u, pw->outputs[0], OpType::kReduceMean, &k);
  if (!mean2 || !is_last_axis_mean(g, *mean2)) return false;
  chain.push_back(k);
  const Node* add_eps = next(g, u, mean2->outputs[0], OpType::kAdd, &k);
  double eps = 0;
  if (!add_eps || !constant_scalar(g, other_operand(*add_eps, mean2->outputs[0]), &eps)) return false;
  chain.push_back(k);
  const Node* sq = next(g, u, add_eps->outputs[0], OpType::kSqrt, &k);
  if (!sq) return false;
  chain.push_back(k);
  if (u.sole_consumer(sq->outputs[0]) != div_i || div->inputs.size() != 2 || div->inputs[0] != d ||
      div->inputs[1] != sq->outputs[0])
    return false;
  chain.push_back(div_i);
  int32_t out = div->outputs[0];

  int32_t gamma = -1, beta = -1;
  if (const Node* mul = next(g, u, out, OpType::kMul, &k)) {
    int32_t o = other_operand(*mul, out);
    if (o >= 0 && per_channel_const(g, o, c)) {
      gamma = o;
      chain.push_back(k);
      out = mul->outputs[0];
      if (const Node* add = next(g, u, out, OpType::kAdd, &k)) {
        int32_t b = other_operand(*add, out);
        if (b >= 0 && per_channel_const(g, b, c)) {
          beta = b;
          chain.push_back(k);
          out = add->outputs[0];
        }
      }
    }
  }
  if (tensor(g, out).shape != xs) return false;  // gamma/beta must not broadcast x up

  const std::string base = mean1.name;
  // Runtime LayerNormalization takes [C] scale and bias; synthesise the
  // identity ones when the model has no affine part.
  std::vector<float> vals(static_cast<size_t>(c));
  auto as_vector = [&](int32_t t, float fill, const char* suffix) {
    if (t >= 0 && tensor(g, t).shape == Shape{c}) return t;
    if (t >= 0) {
      const float* p = tensor(g, t).as<float>();
      vals.assign(p, p + c);
    } else {
      vals.assign(static_cast<size_t>(c), fill);
    }
    return g.add_constant(unique_tensor_name(g, base + suffix), DType::kFloat32, Shape{c}, vals.data());
  };
  gamma = as_vector(gamma, 1.f, ".scale");
  beta = as_vector(beta, 0.f, ".bias");

  Node ln;
  ln.name = base;
  ln.op = OpType::kLayerNormalization;
  ln.inputs = {x, gamma, beta};
  ln.outputs = {out};
  ln.set_attr_int("axis", -1);
  ln.set_attr_float("epsilon", static_cast<float>(eps));
  replace_matched(g, chain, *std::max_element(chain.begin(), chain.end()), std::move(ln), remove);
  return true;
}

}  // namespace

Status fuse_layernorm(Graph& g) {
  fuse_from_each(g, OpType::kReduceMean, fuse_at);
  return {};
}

}  // namespace synet
