#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

// A Pad whose constant pads are all zero copies its input unchanged, in any
// mode. Exporters emit these: the PSP head's adaptive pools pad the map to a
// multiple of the bin count, which at 30x40 is already one, so
// lort_r50_psp copied 2048x30x40 floats three times for nothing.
bool is_zero_pad(const Graph& g, const Node& node) {
  if (node.op != OpType::kPad || node.inputs.empty() || node.outputs.size() != 1 || node.inputs[0] < 0) return false;
  if (node.inputs.size() == 1) {  // opset < 11: pads is an attribute
    for (int64_t v : node.attr_ints("pads"))
      if (v != 0) return false;
  } else {
    if (node.inputs[1] < 0) return false;
    const TensorInfo& pads = g.tensors[static_cast<size_t>(node.inputs[1])];
    if (!pads.is_constant() || pads.dtype != DType::kInt64 || pads.data == nullptr) return false;
    const int64_t n = pads.shape.numel();
    for (int64_t k = 0; k < n; ++k)
      if (pads.as<int64_t>()[k] != 0) return false;
  }
  const TensorInfo& in = g.tensors[static_cast<size_t>(node.inputs[0])];
  const TensorInfo& out = g.tensors[static_cast<size_t>(node.outputs[0])];
  return in.shape == out.shape && in.dtype == out.dtype;
}

// A Transpose that keeps the order of every axis longer than 1 moves no
// data: it is a Reshape, which the planner aliases instead of copying.
// torchvision's ViT swaps batch and sequence around each attention block
// ([1, 197, 768] <-> [197, 1, 768]), two copies per layer for nothing.
bool is_size1_transpose(const Graph& g, const Node& node) {
  if (node.op != OpType::kTranspose || node.inputs.size() != 1 || node.outputs.size() != 1 || node.inputs[0] < 0)
    return false;
  const Shape& in = g.tensors[static_cast<size_t>(node.inputs[0])].shape;
  std::vector<int64_t> perm = node.attr_ints("perm");
  if (perm.empty())
    for (int i = in.rank - 1; i >= 0; --i) perm.push_back(i);  // ONNX's default: reverse the axes
  if (static_cast<int>(perm.size()) != in.rank) return false;
  int64_t last = -1;
  for (int64_t a : perm) {
    if (a < 0 || a >= in.rank) return false;
    if (in[static_cast<int>(a)] == 1) continue;
    if (a < last) return false;
    last = a;
  }
  return true;
}

}  // namespace

Status remove_identity(Graph& g) {
  for (Node& node : g.nodes)
    if (is_zero_pad(g, node)) {
      node.op = OpType::kIdentity;
      node.inputs.resize(1);
      node.attrs.clear();
    }
  for (Node& node : g.nodes)
    if (is_size1_transpose(g, node)) {
      const Shape& out = g.tensors[static_cast<size_t>(node.outputs[0])].shape;
      const std::vector<int64_t> dims(out.dims.begin(), out.dims.begin() + out.rank);
      const int32_t shape = g.add_constant(unique_tensor_name(g, node.name + "_shape"), DType::kInt64,
                                           Shape{static_cast<int64_t>(dims.size())}, dims.data());
      node.op = OpType::kReshape;
      node.inputs.push_back(shape);
      node.attrs.clear();
    }
  std::vector<uint8_t> remove(g.nodes.size(), 0);
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    Node& node = g.nodes[i];
    if (node.op != OpType::kIdentity || node.inputs.size() != 1 || node.outputs.size() != 1 || node.inputs[0] < 0)
      continue;
    const int32_t in = node.inputs[0];
    const int32_t out = node.outputs[0];
    TensorUses uses = compute_uses(g);
    if (!uses.is_graph_output[static_cast<size_t>(out)]) {
      replace_reads(g, out, in);
      remove[i] = 1;
      node.inputs.clear();  // so later iterations' use counts ignore it
      node.outputs.clear();
      continue;
    }
    // The output name is part of the model's interface: keep it by renaming
    // the producer's output instead, when the input is a plain intermediate.
    const int32_t p = uses.producer[static_cast<size_t>(in)];
    if (p < 0 || uses.is_graph_output[static_cast<size_t>(in)]) continue;  // input/constant: keep the copy
    for (int32_t& t : g.nodes[static_cast<size_t>(p)].outputs)
      if (t == in) t = out;
    replace_reads(g, in, out);
    remove[i] = 1;
    node.inputs.clear();  // so later iterations' use counts ignore it
    node.outputs.clear();
  }
  erase_nodes(g, remove);
  return {};
}

}  // namespace synet
