// MatMul(X, constant W [K, N]) whose product only Slices read, cutting it
// into column windows that tile [0, N) => one MatMul with `split` outputs
// (ops/compute/matmul_op.cpp): the GEMM stores each tile straight into its
// window, and the Slices' copies are gone. A ViT's QKV projection is cut
// into Q, K and V this way (vit_b16: 36 Slices, 1.2-1.4 ms of ~110).
//
// Fused only when every reader of the product is such a Slice (a constant
// start and end on the last axis, step 1), the windows are disjoint and
// cover every column, there are 2 to 8 of them, and the product is not a
// graph output. Runs after fuse_matmul_bias, so the bias rides along.
#include <algorithm>
#include <string>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

constexpr size_t kMaxWindows = 8;  // SgemmColumnWindows::kMax

// Slice parameter i (1 starts, 2 ends, 3 axes, 4 steps) as one integer: a
// one-element constant input (opset 10+) or attribute (opset 1). `absent`
// is the value when it is not given (axes and steps have defaults).
bool slice_value(const Graph& g, const Node& s, size_t i, const char* attr, bool has_default, double absent,
                 double* v) {
  if (s.inputs.size() > 1) {
    if (i >= s.inputs.size() || s.inputs[i] < 0) {
      *v = absent;
      return has_default;
    }
    return constant_scalar(g, s.inputs[i], v);
  }
  if (s.find_attr(attr) == nullptr) {
    *v = absent;
    return has_default;
  }
  const std::vector<int64_t> ints = s.attr_ints(attr);
  if (ints.size() != 1) return false;
  *v = static_cast<double>(ints[0]);
  return true;
}

struct Window {
  int64_t start = 0, width = 0;
  int32_t node = -1, out = -1;
};

// The column window Slice `s` takes of y (rank r, N columns), or false.
bool window_of(const Graph& g, const Node& s, const Shape& y_shape, Window* w) {
  if (s.op != OpType::kSlice || s.outputs.size() != 1) return false;
  const int r = y_shape.rank;
  const int64_t n = y_shape[r - 1];
  double start, end, axis, step;  // NOLINT: end is read for its constancy only
  if (!slice_value(g, s, 1, "starts", false, 0, &start) || !slice_value(g, s, 2, "ends", false, 0, &end) ||
      !slice_value(g, s, 3, "axes", true, 0, &axis) || !slice_value(g, s, 4, "steps", true, 1, &step))
    return false;
  // Without axes a one-element Slice cuts axis 0: never the columns here (rank >= 2).
  if (step != 1 || !(axis == r - 1 || axis == -1)) return false;
  const Shape& out = tensor(g, s.outputs[0]).shape;
  if (out.rank != r) return false;
  for (int d = 0; d + 1 < r; ++d)
    if (out[d] != y_shape[d]) return false;
  // The end is only required to be constant: the resolved output shape
  // already holds the clamped width.
  int64_t b = static_cast<int64_t>(start);
  if (b < 0) b += n;
  b = std::clamp<int64_t>(b, 0, n);
  w->start = b;
  w->width = out[r - 1];
  w->out = s.outputs[0];
  return w->width >= 1;
}

bool fuse_at(Graph& g, size_t mi, std::vector<uint8_t>& remove) {
  const Node& mm = g.nodes[mi];
  if (mm.outputs.size() != 1 || mm.inputs.size() < 2 || mm.find_attr("split") != nullptr) return false;
  const TensorInfo& w = tensor(g, mm.inputs[1]);
  if (!w.is_constant() || w.dtype != DType::kFloat32 || w.shape.rank != 2) return false;
  const int32_t y = mm.outputs[0];
  const Shape& ys = tensor(g, y).shape;
  if (ys.rank < 2 || tensor(g, mm.inputs[0]).shape.rank < 2) return false;
  const TensorUses uses = compute_uses(g);
  if (uses.is_graph_output[static_cast<size_t>(y)]) return false;
  const std::vector<int32_t>& readers = uses.consumers[static_cast<size_t>(y)];
  if (readers.size() < 2 || readers.size() > kMaxWindows) return false;
  std::vector<Window> wins;
  for (int32_t ri : readers) {
    const Node& s = g.nodes[static_cast<size_t>(ri)];
    Window win;
    if (s.inputs.empty() || s.inputs[0] != y || !window_of(g, s, ys, &win)) return false;
    for (size_t i = 1; i < s.inputs.size(); ++i)
      if (s.inputs[i] == y) return false;
    win.node = ri;
    wins.push_back(win);
  }
  std::sort(wins.begin(), wins.end(), [](const Window& a, const Window& b) { return a.start < b.start; });
  int64_t next = 0;
  for (const Window& win : wins) {
    if (win.start != next) return false;  // a gap or an overlap
    next += win.width;
  }
  if (next != ys[ys.rank - 1]) return false;
  Node fused = mm;
  fused.outputs.clear();
  std::vector<int64_t> split;
  std::vector<int32_t> matched = {static_cast<int32_t>(mi)};
  for (const Window& win : wins) {
    fused.outputs.push_back(win.out);
    split.push_back(win.width);
    matched.push_back(win.node);
  }
  fused.set_attr_ints("split", split);
  replace_matched(g, matched, static_cast<int32_t>(mi), std::move(fused), remove);
  return true;
}

}  // namespace

Status split_linear_outputs(Graph& g) {
  fuse_from_each(g, OpType::kMatMul, fuse_at);
  return {};
}

}  // namespace synet
