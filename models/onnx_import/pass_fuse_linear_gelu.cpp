// A linear layer's GELU moved into its GEMM's tile store:
//   MatMul(X, constant W [K, N] [, bias]) -> Gelu  =>  MatMul(activation = "gelu")
// Each ViT block's MLP has one (fc1: [197, 3072] on vit_b16); unfused, the
// Gelu is another read and write of that activation, which by then has left
// L1 and half of which the other core wrote. Fused, the MatMul applies the
// Gelu op's own vector code to each tile's rows while they are in L1, so the
// output does not change by a bit.
//
// Only a MatMul with constant 2-D float weights (it runs on the packed GEMM,
// whose epilogue calls the GELU), one output (not `split`), no residual and
// no activation yet, whose product is read by the Gelu alone and is not a
// graph output. Runs after fuse_matmul_bias (the bias comes first) and
// before fuse_linear_residual, which leaves a MatMul with an activation
// alone (its residual would have to be added after the GELU).
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

bool fuse_at(Graph& g, size_t mi, std::vector<uint8_t>& remove) {
  const Node& mm = g.nodes[mi];
  if (mm.outputs.size() != 1 || mm.inputs.size() < 2 || mm.inputs.size() > 3) return false;
  if (mm.find_attr("split") != nullptr || mm.find_attr("activation") != nullptr) return false;
  if (!is_const_f32(g, mm.inputs[1]) || tensor(g, mm.inputs[1]).shape.rank != 2) return false;
  if (tensor(g, mm.outputs[0]).dtype != DType::kFloat32) return false;
  const TensorUses uses = compute_uses(g);
  const int32_t gi = uses.sole_consumer(mm.outputs[0]);
  if (gi < 0) return false;
  const Node& gelu = g.nodes[static_cast<size_t>(gi)];
  if (gelu.op != OpType::kGelu || gelu.inputs.size() != 1 || gelu.outputs.size() != 1) return false;
  if (gelu.attr_string("approximate", "none") != "none") return false;
  Node fused = g.nodes[mi];
  fused.set_attr_string("activation", "gelu");
  fused.outputs[0] = gelu.outputs[0];
  replace_matched(g, {static_cast<int32_t>(mi), gi}, gi, std::move(fused), remove);
  return true;
}

}  // namespace

Status fuse_linear_gelu(Graph& g) {
  fuse_from_each(g, OpType::kMatMul, fuse_at);
  return {};
}

}  // namespace synet
