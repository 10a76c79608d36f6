// Attention between head-split Transposes -> Attention on the operands as
// the Linear layers made them (token_major = 1):
//   Y = Transpose(Attention(Transpose(Q'), Transpose(K'), Transpose(V')))
// with every Transpose swapping the two axes before the last ([S, H, D] <->
// [H, S, D]) becomes Y = Attention(Q', K', V', token_major = 1). vit_b16
// (nn.MultiheadAttention) exports [S, B·H, D] -> [B·H, S, D] per operand and
// back, perm [1, 0, 2]: four copies of a [197, 768] activation per layer.
// PyTorch 2's SDPA exports [B, S, H, D] -> [B, H, S, D], perm [0, 2, 1, 3]:
// the same rule.
//
// Fused only when all four Transposes are there; each operand Transpose's
// output is read by this Attention alone (an operand something else reads
// must still be materialised) and none is a graph output; the Attention's
// output is read by the Transpose alone; the node is not token-major yet, K
// is not transposed and there are no INT8 score attributes; and the op's
// infer() accepts the new inputs and gives the output Transpose's shape.
#include <vector>

#include "graph_edit.h"
#include "ops/op_def.h"
#include "passes.h"

namespace synet {

namespace {

// A Transpose whose explicit perm swaps axes rank-3 and rank-2 only.
bool swaps_heads_and_tokens(const Graph& g, const Node& t) {
  if (t.op != OpType::kTranspose || t.inputs.size() != 1 || t.outputs.size() != 1) return false;
  if (t.find_attr("perm") == nullptr) return false;  // the default reverses every axis
  const int rank = tensor(g, t.inputs[0]).shape.rank;
  const std::vector<int64_t> perm = t.attr_ints("perm");
  if (rank < 3 || perm.size() != static_cast<size_t>(rank)) return false;
  for (int d = 0; d < rank; ++d) {
    const int want = d == rank - 3 ? rank - 2 : d == rank - 2 ? rank - 3 : d;
    if (perm[static_cast<size_t>(d)] != want) return false;
  }
  return true;
}

bool infer_gives(const Node& att, const Graph& g, const int32_t (&in)[3], const TensorInfo& want) {
  const OpDef* def = find_op_def(OpType::kAttention);
  if (def == nullptr) return false;
  const TensorInfo* ins[] = {&tensor(g, in[0]), &tensor(g, in[1]), &tensor(g, in[2])};
  TensorInfo out;
  TensorInfo* outs[] = {&out};
  if (!def->infer(NodeView{att, ins, outs}).ok()) return false;
  return out.dtype == want.dtype && out.shape == want.shape;
}

bool fuse_at(Graph& g, size_t ai, std::vector<uint8_t>& remove) {
  const TensorUses u = compute_uses(g);
  const Node& att = g.nodes[ai];
  if (att.inputs.size() != 3 || att.outputs.size() != 1) return false;
  if (att.attr_int("token_major", 0) != 0 || att.attr_int("k_transposed", 0) != 0 ||
      att.find_attr("q_scale") != nullptr)
    return false;
  const int32_t at = static_cast<int32_t>(ai);
  std::vector<int32_t> chain{at};
  int32_t src[3];
  for (size_t i = 0; i < 3; ++i) {
    const int32_t t = att.inputs[i];
    const int32_t p = u.producer[static_cast<size_t>(t)];
    if (p < 0 || !swaps_heads_and_tokens(g, g.nodes[static_cast<size_t>(p)])) return false;
    if (u.is_graph_output[static_cast<size_t>(t)]) return false;
    for (int32_t c : u.consumers[static_cast<size_t>(t)])
      if (c != at) return false;  // Q and K may be one tensor; nothing else may read it
    src[i] = g.nodes[static_cast<size_t>(p)].inputs[0];
    bool seen = false;
    for (int32_t n : chain) seen = seen || n == p;
    if (!seen) chain.push_back(p);
  }
  const int32_t ot = u.sole_consumer(att.outputs[0]);
  if (ot < 0 || !swaps_heads_and_tokens(g, g.nodes[static_cast<size_t>(ot)])) return false;
  chain.push_back(ot);

  Node fused = att;
  fused.set_attr_int("token_major", 1);
  const int32_t y = g.nodes[static_cast<size_t>(ot)].outputs[0];
  if (!infer_gives(fused, g, src, tensor(g, y))) return false;
  fused.inputs = {src[0], src[1], src[2]};
  fused.outputs = {y};
  replace_matched(g, chain, ot, std::move(fused), remove);
  return true;
}

}  // namespace

Status attention_token_major(Graph& g) {
  fuse_from_each(g, OpType::kAttention, fuse_at);
  return {};
}

}  // namespace synet
