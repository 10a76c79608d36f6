#include "linear_match.h"

namespace synet::calib {

namespace {

int32_t input_at(const Node& n, int i) { return static_cast<size_t>(i) < n.inputs.size() ? n.inputs[i] : -1; }

const TensorInfo* tensor(const Graph& g, int32_t t) { return t >= 0 ? &g.tensors[static_cast<size_t>(t)] : nullptr; }

bool constant_float(const TensorInfo* t) {
  return t != nullptr && t->is_constant() && t->data != nullptr && t->dtype == DType::kFloat32;
}

// A constant that broadcasts as one value per feature along the last axis
// only ([F], [1, F], [1, 1, F] ...), and no wider than `max_rank`.
bool per_feature(const TensorInfo* t, int64_t features, int max_rank) {
  if (!constant_float(t) || t->shape.rank < 1 || t->shape.rank > max_rank) return false;
  if (t->shape[t->shape.rank - 1] != features) return false;
  return t->shape.numel() == features;
}

}  // namespace

std::string linear_fp32_reason(const Graph& g, const Node& n) {
  if (n.op != OpType::kMatMul && n.op != OpType::kGemm) return "not a MatMul or Gemm";
  if (n.outputs.size() != 1)
    return "split outputs (a .synet from `synet convert`; calibrate the .onnx file to quantize it)";
  if (input_at(n, 3) >= 0)
    return "residual fused (a .synet from `synet convert`; calibrate the .onnx file to quantize it)";
  const TensorInfo* x = tensor(g, input_at(n, 0));
  const TensorInfo* w = tensor(g, input_at(n, 1));
  if (x == nullptr || x->dtype != DType::kFloat32) return "input is not float32";
  if (!constant_float(w) || w->shape.rank != 2) return "second operand is not a constant 2-D weight";
  if (x->shape.rank < 2) return "input is 1-D";
  if (n.op == OpType::kMatMul && input_at(n, 2) >= 0 && !per_feature(tensor(g, input_at(n, 2)), w->shape[1], 1))
    return "bias is not a constant per-feature vector";
  if (n.op == OpType::kGemm) {
    if (n.attr_int("transA", 0) != 0) return "transA = 1";
    if (n.attr_float("alpha", 1.f) != 1.f) return "alpha != 1";
    const TensorInfo* c = tensor(g, input_at(n, 2));
    if (c != nullptr) {
      if (n.attr_float("beta", 1.f) != 1.f) return "beta != 1";
      const int64_t f = n.attr_int("transB", 0) != 0 ? w->shape[0] : w->shape[1];
      if (!per_feature(c, f, 2)) return "C is not a constant per-feature bias";
    }
  }
  return "";
}

std::vector<int> count_readers(const Graph& g) {
  std::vector<int> r(g.tensors.size(), 0);
  for (const Node& n : g.nodes)
    for (int32_t t : n.inputs)
      if (t >= 0) ++r[static_cast<size_t>(t)];
  for (int32_t t : g.outputs) ++r[static_cast<size_t>(t)];
  return r;
}

LinearMatch match_linear(const Graph& g, size_t node_index, const std::vector<int>& readers) {
  const Node& n = g.nodes[node_index];
  LinearMatch m;
  m.x = n.inputs[0];
  m.y = n.outputs[0];
  const TensorInfo& w = g.tensors[static_cast<size_t>(n.inputs[1])];
  const bool trans_b = n.op == OpType::kGemm && n.attr_int("transB", 0) != 0;
  m.k = trans_b ? w.shape[1] : w.shape[0];
  m.features = trans_b ? w.shape[0] : w.shape[1];
  if (n.op == OpType::kGemm || input_at(n, 2) >= 0) {
    m.bias = input_at(n, 2);  // Gemm's C, or the bias the importer fused into the MatMul
    return m;
  }
  // MatMul + Add(bias): fuse when the Add is the only reader of the product
  // (so nothing else needs the bias-free value) and its other operand is a
  // per-feature constant that cannot widen the output by broadcasting.
  if (readers[static_cast<size_t>(m.y)] != 1) return m;
  const int out_rank = g.tensors[static_cast<size_t>(m.y)].shape.rank;
  for (size_t j = node_index + 1; j < g.nodes.size(); ++j) {
    const Node& a = g.nodes[j];
    if (a.op != OpType::kAdd || a.inputs.size() != 2) continue;
    const int side = a.inputs[0] == m.y ? 1 : a.inputs[1] == m.y ? 0 : -1;
    if (side < 0) continue;
    const int32_t b = a.inputs[static_cast<size_t>(side)];
    if (b != m.y && per_feature(tensor(g, b), m.features, out_rank)) {
      m.bias = b;
      m.fused_add = static_cast<int>(j);
      m.y = a.outputs[0];
    }
    break;
  }
  return m;
}

std::vector<float> linear_weights_fk(const Graph& g, const Node& n, const LinearMatch& m) {
  const TensorInfo& w = g.tensors[static_cast<size_t>(n.inputs[1])];
  const float* src = w.as<float>();
  const bool trans_b = n.op == OpType::kGemm && n.attr_int("transB", 0) != 0;
  std::vector<float> out(static_cast<size_t>(m.features * m.k));
  for (int64_t f = 0; f < m.features; ++f)
    for (int64_t k = 0; k < m.k; ++k)
      out[static_cast<size_t>(f * m.k + k)] = trans_b ? src[f * m.k + k] : src[k * m.features + f];
  return out;
}

}  // namespace synet::calib
