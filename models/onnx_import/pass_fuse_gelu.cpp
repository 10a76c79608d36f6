// PyTorch 1.13 exports exact GELU as
//   Mul(Mul(x, Add(Erf(Div(x, 1.4142135)), 1)), 0.5)
// We also accept Mul(x, 0.70710677) for the Div, either operand order of the
// Adds/Muls, and the 0.5 applied to x first: Mul(Mul(x, 0.5), erf + 1).
#include <algorithm>
#include <cmath>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

bool near(double v, double target) { return std::fabs(v - target) <= 1e-4 * std::fabs(target); }

// For a binary node reading `t`, the other operand (-1 if it reads `t` twice).
int32_t other_operand(const Node& n, int32_t t) {
  if (n.inputs.size() != 2 || n.outputs.size() != 1) return -1;
  if (n.inputs[0] == t && n.inputs[1] != t) return n.inputs[1];
  if (n.inputs[1] == t && n.inputs[0] != t) return n.inputs[0];
  return -1;
}

bool scalar_operand(const Graph& g, const Node& n, int32_t t, double target) {
  double v = 0;
  return constant_scalar(g, other_operand(n, t), &v) && near(v, target);
}

bool fuse_at(Graph& g, size_t ei, std::vector<uint8_t>& remove) {
  const TensorUses u = compute_uses(g);
  const Node& erf = g.nodes[ei];
  if (erf.inputs.size() != 1 || erf.outputs.size() != 1 || erf.inputs[0] < 0) return false;
  // x / sqrt(2), or x * (1/sqrt(2))
  const int32_t scaled = erf.inputs[0];
  const int32_t pre = u.producer[static_cast<size_t>(scaled)];
  if (pre < 0 || u.sole_consumer(scaled) != static_cast<int32_t>(ei)) return false;
  const Node& scale = g.nodes[static_cast<size_t>(pre)];
  int32_t x = -1;
  double v = 0;
  if (scale.op == OpType::kDiv && scale.inputs.size() == 2 && constant_scalar(g, scale.inputs[1], &v) &&
      near(v, std::sqrt(2.0)))
    x = scale.inputs[0];
  if (scale.op == OpType::kMul && scale.inputs.size() == 2) {
    for (int s = 0; s < 2; ++s)
      if (constant_scalar(g, scale.inputs[static_cast<size_t>(s)], &v) && near(v, std::sqrt(0.5)))
        x = scale.inputs[static_cast<size_t>(1 - s)];
  }
  if (x < 0 || tensor(g, x).dtype != DType::kFloat32) return false;
  std::vector<int32_t> chain{pre, static_cast<int32_t>(ei)};

  int32_t k = u.sole_consumer(erf.outputs[0]);
  if (k < 0 || g.nodes[static_cast<size_t>(k)].op != OpType::kAdd ||
      !scalar_operand(g, g.nodes[static_cast<size_t>(k)], erf.outputs[0], 1.0))
    return false;
  chain.push_back(k);
  const int32_t one_plus = g.nodes[static_cast<size_t>(k)].outputs[0];
  k = u.sole_consumer(one_plus);
  if (k < 0 || g.nodes[static_cast<size_t>(k)].op != OpType::kMul) return false;
  const Node& m1 = g.nodes[static_cast<size_t>(k)];
  const int32_t m1_other = other_operand(m1, one_plus);
  chain.push_back(k);
  int32_t out = -1;
  if (m1_other == x) {
    // (x * (1 + erf)) * 0.5
    int32_t k2 = u.sole_consumer(m1.outputs[0]);
    if (k2 < 0 || g.nodes[static_cast<size_t>(k2)].op != OpType::kMul ||
        !scalar_operand(g, g.nodes[static_cast<size_t>(k2)], m1.outputs[0], 0.5))
      return false;
    chain.push_back(k2);
    out = g.nodes[static_cast<size_t>(k2)].outputs[0];
  } else if (m1_other >= 0) {
    // (x * 0.5) * (1 + erf)
    const int32_t hp = u.producer[static_cast<size_t>(m1_other)];
    if (hp < 0 || u.sole_consumer(m1_other) != k) return false;
    const Node& half = g.nodes[static_cast<size_t>(hp)];
    if (half.op != OpType::kMul || other_operand(half, x) < 0 || !scalar_operand(g, half, x, 0.5)) return false;
    chain.push_back(hp);
    out = m1.outputs[0];
  } else {
    return false;
  }
  if (tensor(g, out).shape != tensor(g, x).shape) return false;

  Node gelu;
  gelu.name = g.nodes[ei].name;
  gelu.op = OpType::kGelu;
  gelu.inputs = {x};
  gelu.outputs = {out};
  replace_matched(g, chain, *std::max_element(chain.begin(), chain.end()), std::move(gelu), remove);
  return true;
}

}  // namespace

Status fuse_gelu(Graph& g) {
  fuse_from_each(g, OpType::kErf, fuse_at);
  return {};
}

}  // namespace synet
