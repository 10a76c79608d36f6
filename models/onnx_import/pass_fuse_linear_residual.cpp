// A linear layer's residual Add moved into its GEMM's tile store:
//   MatMul | Gemm -> [Reshape ...] -> Add(., R)  =>  MatMul | Gemm (input 3 = R) -> [Reshape ...]
// Each half of a ViT block ends in such an Add, after fc2's MatMul and
// after out_proj's Gemm (reached through the two Reshapes that torch's
// MultiheadAttention export puts there); unfused, each is one more pass
// over a [197, 768] activation, half of it written by the other core.
//
// Only layers with constant 2-D weights (they run on the packed GEMM, whose
// epilogue adds R) and one output (not `split`), and a Gemm only when its C
// is absent or constant (the epilogue has one residual). The Add must not
// broadcast (R, the Reshapes' output and the Add's output share one shape),
// and the layer's output and every Reshape's must have the next node as
// their only reader. Reshape keeps the row-major element order, so R is
// added in the layer's own output order. The Reshapes stay, the last one
// writing the Add's output tensor. The fused layer takes the Add's place (R
// may be computed after the layer), so the pass re-sorts the graph.
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

bool fusable_linear(const Graph& g, const Node& n) {
  if (n.outputs.size() != 1 || n.inputs.size() < 2 || n.inputs.size() > 3) return false;
  if (n.find_attr("split") != nullptr || tensor(g, n.outputs[0]).dtype != DType::kFloat32) return false;
  if (!is_const_f32(g, n.inputs[1]) || tensor(g, n.inputs[1]).shape.rank != 2) return false;
  if (n.op == OpType::kGemm)
    return n.inputs.size() < 3 || n.inputs[2] < 0 || is_const_f32(g, n.inputs[2]);
  return tensor(g, n.inputs[0]).shape.rank >= 2;
}

bool fuse_at(Graph& g, size_t li, std::vector<uint8_t>& remove) {
  if (!fusable_linear(g, g.nodes[li])) return false;
  const TensorUses uses = compute_uses(g);
  std::vector<int32_t> reshapes;
  int32_t cur = g.nodes[li].outputs[0];
  int32_t k = uses.sole_consumer(cur);
  while (k >= 0 && g.nodes[static_cast<size_t>(k)].op == OpType::kReshape &&
         g.nodes[static_cast<size_t>(k)].inputs[0] == cur && g.nodes[static_cast<size_t>(k)].outputs.size() == 1) {
    reshapes.push_back(k);
    cur = g.nodes[static_cast<size_t>(k)].outputs[0];
    k = uses.sole_consumer(cur);
  }
  if (k < 0 || g.nodes[static_cast<size_t>(k)].op != OpType::kAdd) return false;
  const Node& add = g.nodes[static_cast<size_t>(k)];
  if (add.inputs.size() != 2 || add.outputs.size() != 1) return false;
  // `cur` has one reader, so `residual` cannot depend on the layer.
  const int32_t residual = add.inputs[0] == cur ? add.inputs[1] : add.inputs[0];
  if (residual < 0 || residual == cur || tensor(g, residual).dtype != DType::kFloat32 ||
      tensor(g, residual).shape != tensor(g, cur).shape || tensor(g, add.outputs[0]).shape != tensor(g, cur).shape)
    return false;

  Node fused = g.nodes[li];
  fused.inputs.resize(4, -1);
  fused.inputs[3] = residual;
  if (reshapes.empty()) {
    fused.outputs[0] = add.outputs[0];
  } else {
    g.nodes[static_cast<size_t>(reshapes.back())].outputs[0] = add.outputs[0];
  }
  replace_matched(g, {k, static_cast<int32_t>(li)}, k, std::move(fused), remove);
  return true;
}

}  // namespace

Status fuse_linear_residual(Graph& g) {
  fuse_from_each(g, OpType::kMatMul, fuse_at);
  fuse_from_each(g, OpType::kGemm, fuse_at);
  return topo_sort(g);
}

}  // namespace synet
