// MatMul(X, W) -> Add(., b) => MatMul(X, W, b): the bias goes into the GEMM's
// tile store instead of a second pass over the output. Transformer exports
// write every Linear on 3-D activations this way (vit_b16: 36 bias Adds,
// each a full read and write of a [197, N] activation).
//
// Fused only when W is a constant 2-D weight [K, N] (so the MatMul runs on
// packed weights with an epilogue), b a constant float32 holding N values
// along the last axis ([N], or [1, ..., 1, N] no higher in rank than the
// MatMul's output), and the product has the Add as its only reader and is
// not a graph output. The fused MatMul writes the Add's output tensor.
#include <string>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

// b's N values along the last axis of a rank-`out_rank` result, or false.
bool is_feature_bias(const Graph& g, int32_t b, int64_t n, int out_rank) {
  if (b < 0 || !is_const_f32(g, b)) return false;
  const Shape& s = tensor(g, b).shape;
  if (s.rank < 1 || s.rank > out_rank || s[s.rank - 1] != n) return false;
  for (int i = 0; i + 1 < s.rank; ++i)
    if (s[i] != 1) return false;
  return true;
}

bool fuse_at(Graph& g, size_t mi, std::vector<uint8_t>& remove) {
  const TensorUses uses = compute_uses(g);
  const Node& mm = g.nodes[mi];
  if (mm.inputs.size() != 2 || mm.outputs.size() != 1) return false;
  const TensorInfo& w = tensor(g, mm.inputs[1]);
  if (!w.is_constant() || w.dtype != DType::kFloat32 || w.shape.rank != 2) return false;
  const int32_t y = mm.outputs[0];
  const int32_t ai = uses.sole_consumer(y);
  if (ai < 0) return false;
  const Node& add = g.nodes[static_cast<size_t>(ai)];
  if (add.op != OpType::kAdd || add.inputs.size() != 2 || add.outputs.size() != 1) return false;
  const int32_t b = add.inputs[0] == y ? add.inputs[1] : add.inputs[0];
  const TensorInfo& yt = tensor(g, y);
  if (!is_feature_bias(g, b, w.shape[1], yt.shape.rank)) return false;
  if (tensor(g, add.outputs[0]).shape != yt.shape) return false;  // the Add broadcast nothing into y
  int32_t bias = b;
  if (tensor(g, b).shape.rank != 1) {
    // As [N]. Copied out first: adding a constant may move the graph's storage.
    const int64_t n = w.shape[1];
    const std::vector<float> values(tensor(g, b).as<float>(), tensor(g, b).as<float>() + n);
    bias = g.add_constant(unique_tensor_name(g, tensor(g, b).name + "_bias"), DType::kFloat32, Shape{n}, values.data());
  }
  Node fused = g.nodes[mi];
  fused.inputs.push_back(bias);
  fused.outputs[0] = add.outputs[0];
  replace_matched(g, {static_cast<int32_t>(mi), ai}, ai, std::move(fused), remove);
  return true;
}

}  // namespace

Status fuse_matmul_bias(Graph& g) {
  fuse_from_each(g, OpType::kMatMul, fuse_at);
  return {};
}

}  // namespace synet
