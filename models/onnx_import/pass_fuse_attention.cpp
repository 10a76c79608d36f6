// Scaled dot-product attention -> one Attention node:
//   S = MatMul(Q', Kt')            Q' = Q [* c | / c]...,  Kt' = Kt [* c | / c]...
//   S' = S [* c | / c]...          (scale on either side of the MatMul, or none)
//   Y = MatMul(Softmax(S', axis = -1), V)
// c are scalar float constants; their product (quotient for Div) is `scale`.
// PyTorch 1.13's nn.MultiheadAttention exports Div(Q, sqrt(D)) and
// Kt = Transpose(K.view(S, B·H, D), perm [1, 2, 0]); PyTorch 2's SDPA scales Q
// and Kt by sqrt(scale) each; both are covered.
//
// Kt is the MatMul operand [..., D, S_k]. When it comes from a Transpose that
// nothing else reads, swapping the last two entries of its perm yields
// K [..., S_k, D]: that Transpose is dropped if the new perm is the identity,
// otherwise rewritten to it (a [1, 0, 2] head split copies whole rows, where
// [1, 2, 0] scatters single floats). Any other Kt is passed as is with
// k_transposed = 1.
//
// Fused only when every absorbed intermediate has this chain as its only
// reader and is not a graph output, the Softmax is over the last axis, and
// the Attention op's own infer() accepts the shapes (equal leading dims, no
// broadcasting) and gives the second MatMul's output shape.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "graph_edit.h"
#include "ops/op_def.h"
#include "passes.h"

namespace synet {

namespace {

// If node n scales `x` by a scalar constant (Mul either way round, Div with
// the constant second), multiplies *scale by it and returns x; else -1.
int32_t scaled_operand(const Graph& g, const Node& n, double* scale) {
  if ((n.op != OpType::kMul && n.op != OpType::kDiv) || n.inputs.size() != 2 || n.outputs.size() != 1) return -1;
  for (int c = 0; c < 2; ++c) {
    if (n.op == OpType::kDiv && c == 0) continue;  // c / x is not a scale
    const int32_t ct = n.inputs[static_cast<size_t>(c)], x = n.inputs[static_cast<size_t>(1 - c)];
    double v = 0;
    if (x < 0 || !is_const_f32(g, ct) || !constant_scalar(g, ct, &v)) continue;
    // The product must not broadcast x up (a [1,1,1] constant on a rank-2 x).
    if (tensor(g, x).dtype != DType::kFloat32 || tensor(g, x).shape != tensor(g, n.outputs[0]).shape) continue;
    if (n.op == OpType::kDiv && v == 0.0) continue;
    *scale = n.op == OpType::kMul ? *scale * v : *scale / v;
    return x;
  }
  return -1;
}

// Walks back from `t` (read only by node `reader`) through scalar Mul/Div
// nodes whose output only the chain reads; returns the unscaled tensor.
int32_t peel_scales(const Graph& g, const TensorUses& u, int32_t t, int32_t reader, double* scale,
                    std::vector<int32_t>* chain) {
  for (;;) {
    const int32_t p = u.producer[static_cast<size_t>(t)];
    if (p < 0 || u.sole_consumer(t) != reader) return t;
    double s = *scale;
    const int32_t x = scaled_operand(g, g.nodes[static_cast<size_t>(p)], &s);
    if (x < 0) return t;
    *scale = s;
    chain->push_back(p);
    reader = p;
    t = x;
  }
}

bool softmax_over_last_axis(const Graph& g, const Node& n) {
  if (n.op != OpType::kSoftmax || n.inputs.size() != 1 || n.outputs.size() != 1) return false;
  const int rank = tensor(g, n.inputs[0]).shape.rank;
  const bool legacy = n.attr_int("legacy_axis_flatten", 0) == 1;  // flattening [rank-1, rank) is the last axis too
  int64_t axis = n.attr_int("axis", legacy ? 1 : -1);
  if (axis < 0) axis += rank;
  return rank >= 1 && axis == rank - 1;
}

// Runs Attention's infer() on candidate inputs; true when it accepts them and
// yields `want`.
bool attention_accepts(const Node& att, const TensorInfo& q, const TensorInfo& k, const TensorInfo& v,
                       const TensorInfo& want) {
  const OpDef* def = find_op_def(OpType::kAttention);
  if (def == nullptr) return false;
  const TensorInfo* ins[] = {&q, &k, &v};
  TensorInfo out;
  TensorInfo* outs[] = {&out};
  if (!def->infer(NodeView{att, ins, outs}).ok()) return false;
  return out.dtype == want.dtype && out.shape == want.shape;
}

bool fuse_at(Graph& g, size_t mi, std::vector<uint8_t>& remove) {
  const TensorUses u = compute_uses(g);
  const Node& mm1 = g.nodes[mi];
  if (mm1.op != OpType::kMatMul || mm1.inputs.size() != 2 || mm1.outputs.size() != 1) return false;
  const int32_t m1 = static_cast<int32_t>(mi);
  double scale = 1.0;
  std::vector<int32_t> chain{m1};

  // Forward: [scales] -> Softmax -> MatMul(P, V).
  int32_t s = mm1.outputs[0];
  int32_t k = u.sole_consumer(s);
  while (k >= 0 && g.nodes[static_cast<size_t>(k)].op != OpType::kSoftmax) {
    if (scaled_operand(g, g.nodes[static_cast<size_t>(k)], &scale) != s) return false;
    chain.push_back(k);
    s = g.nodes[static_cast<size_t>(k)].outputs[0];
    k = u.sole_consumer(s);
  }
  if (k < 0 || !softmax_over_last_axis(g, g.nodes[static_cast<size_t>(k)])) return false;
  chain.push_back(k);
  const int32_t pt = g.nodes[static_cast<size_t>(k)].outputs[0];
  const int32_t m2 = u.sole_consumer(pt);
  if (m2 < 0) return false;
  const Node& mm2 = g.nodes[static_cast<size_t>(m2)];
  if (mm2.op != OpType::kMatMul || mm2.inputs.size() != 2 || mm2.inputs[0] != pt || mm2.inputs[1] == pt ||
      mm2.outputs.size() != 1)
    return false;
  chain.push_back(m2);
  const int32_t v = mm2.inputs[1];

  // Backward: the scales on Q and on Kt, then Kt's Transpose if any.
  const int32_t q = peel_scales(g, u, mm1.inputs[0], m1, &scale, &chain);
  const int32_t kt = peel_scales(g, u, mm1.inputs[1], m1, &scale, &chain);
  if (!std::isfinite(scale) || q == kt) return false;
  const TensorInfo& kt_info = tensor(g, kt);
  const int rank = kt_info.shape.rank;
  if (rank < 2) return false;
  // The last reader of kt in the chain: the MatMul, or the first scale node.
  const int32_t kt_reader = u.sole_consumer(kt);
  const bool kt_in_chain = kt_reader >= 0 && std::find(chain.begin(), chain.end(), kt_reader) != chain.end();
  const int32_t tp = u.producer[static_cast<size_t>(kt)];
  int32_t k_in = kt;
  bool k_transposed = true, drop_transpose = false, rewrite_transpose = false;
  std::vector<int64_t> perm;
  TensorInfo k_info = kt_info;
  if (tp >= 0 && kt_in_chain && g.nodes[static_cast<size_t>(tp)].op == OpType::kTranspose &&
      g.nodes[static_cast<size_t>(tp)].inputs.size() == 1) {
    const Node& t = g.nodes[static_cast<size_t>(tp)];
    perm = t.attr_ints("perm");
    if (t.find_attr("perm") == nullptr)
      for (int d = rank - 1; d >= 0; --d) perm.push_back(d);
    if (perm.size() == static_cast<size_t>(rank)) {
      std::swap(perm[static_cast<size_t>(rank - 1)], perm[static_cast<size_t>(rank - 2)]);
      bool identity = true;
      for (int d = 0; d < rank; ++d) identity = identity && perm[static_cast<size_t>(d)] == d;
      std::swap(k_info.shape.dims[static_cast<size_t>(rank - 1)], k_info.shape.dims[static_cast<size_t>(rank - 2)]);
      k_transposed = false;
      drop_transpose = identity;
      rewrite_transpose = !identity;
      if (identity) k_in = t.inputs[0];
    }
  }

  Node att;
  att.name = g.nodes[static_cast<size_t>(m2)].name;
  att.op = OpType::kAttention;
  att.set_attr_float("scale", static_cast<float>(scale));
  if (k_transposed) att.set_attr_int("k_transposed", 1);
  if (!attention_accepts(att, tensor(g, q), k_info, tensor(g, v), tensor(g, mm2.outputs[0]))) return false;

  if (drop_transpose) chain.push_back(tp);
  if (rewrite_transpose) {
    Node& t = g.nodes[static_cast<size_t>(tp)];
    k_in = g.add_tensor(unique_tensor_name(g, tensor(g, kt).name + ".k"), DType::kFloat32, k_info.shape,
                        TensorKind::kIntermediate);
    t.outputs[0] = k_in;
    t.set_attr_ints("perm", perm);
  }
  att.inputs = {q, k_in, v};
  att.outputs = {mm2.outputs[0]};
  replace_matched(g, chain, m2, std::move(att), remove);
  return true;
}

}  // namespace

Status fuse_attention(Graph& g) {
  fuse_from_each(g, OpType::kMatMul, fuse_at);
  return {};
}

}  // namespace synet
