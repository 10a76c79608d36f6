// Conv(Concat(X, Resize(P_1), ..., Resize(P_n))) => Conv(X) + sum_i ResizeConv(P_i):
// a PSP head (lort_r50_psp, lort_r18_psp) concatenates the trunk features with
// bilinear upsamplings of 1x1, 2x2, 3x3 and 6x6 pooled maps and convolves the
// lot with a 3x3. The convolution is linear in its input channels, so it
// splits by the Concat's inputs; over an upsampled small map the channel
// mixing then runs on the small map (kernels/common/resize_conv.h). In
// lort_r50_psp that removes half of the fuse convolution, 11.3 of its 22.6
// GMACs, exactly in real arithmetic (rounding differs: floats are summed in
// another order).
//
// The ResizeConv nodes are chained through their residual input, the first
// taking the Conv's own residual if it fused one, and the last feeding the
// Conv's residual, so the bias and activation still come once, at the end.
// The Conv keeps its name and reads the remaining inputs (their own Concat
// when more than one is left, in their order).
//
// Fused when: the Conv is 2-D, group 1, explicit pads, constant float
// weights; its input is a Concat over channels (axis 1) that only it reads
// and that is not a graph output; and a Concat input comes from a Resize of H
// and W only (linear or nearest, constant scales or sizes) that only the
// Concat reads, from a map at most a quarter of the resized size (else the
// GEMM on the small map saves little). At least one Concat input must be
// left for the Conv.
#include <string>
#include <vector>

#include "graph_edit.h"
#include "passes.h"

namespace synet {

namespace {

// A Concat input the rewrite takes out, with its channels' offset in W.
struct Branch {
  int32_t resize = -1;  // node index
  int64_t c0 = 0, channels = 0;
};

bool resize_of_small_map(const Graph& g, const TensorUses& uses, int32_t t, int32_t concat) {
  const int32_t r = uses.producer[static_cast<size_t>(t)];
  if (r < 0 || uses.sole_consumer(t) != concat) return false;
  const Node& n = g.nodes[static_cast<size_t>(r)];
  if (n.op != OpType::kResize || n.inputs.empty() || n.outputs.size() != 1) return false;
  const std::string mode = n.attr_string("mode", "nearest");
  const std::string coord = n.attr_string("coordinate_transformation_mode", "half_pixel");
  if ((mode != "linear" && mode != "nearest") || coord == "tf_crop_and_resize" || n.attr_int("antialias", 0) != 0)
    return false;
  const Shape& in = tensor(g, n.inputs[0]).shape;
  const Shape& out = tensor(g, t).shape;
  if (in.rank != 4 || out.rank != 4 || in[0] != out[0] || in[1] != out[1]) return false;
  return 4 * in[2] * in[3] <= out[2] * out[3];
}

// The scales the Resize's coordinates use: its constant `scales`, or
// out / in when it gives `sizes` (as ops/compute/resize_op.cpp reads them).
bool resize_scales(const Graph& g, const Node& r, std::vector<float>* scales) {
  const Shape& in = tensor(g, r.inputs[0]).shape;
  const Shape& out = tensor(g, r.outputs[0]).shape;
  if (r.inputs.size() > 2 && r.inputs[2] >= 0 && tensor(g, r.inputs[2]).shape.numel() > 0) {
    const TensorInfo& s = tensor(g, r.inputs[2]);
    if (!s.is_constant() || s.dtype != DType::kFloat32 || s.shape.numel() != 4) return false;
    *scales = {s.as<float>()[2], s.as<float>()[3]};
    return true;
  }
  *scales = {static_cast<float>(out[2]) / static_cast<float>(in[2]),
             static_cast<float>(out[3]) / static_cast<float>(in[3])};
  return true;
}

// W's input channels [c0, c0 + n) as a new constant.
int32_t weight_slice(Graph& g, int32_t w, int64_t c0, int64_t n, const std::string& name) {
  const Shape ws = tensor(g, w).shape;
  const int64_t k = ws[2] * ws[3];
  std::vector<float> out(static_cast<size_t>(ws[0] * n * k));
  const float* src = tensor(g, w).as<float>();
  for (int64_t o = 0; o < ws[0]; ++o)
    for (int64_t c = 0; c < n; ++c)
      for (int64_t i = 0; i < k; ++i) out[static_cast<size_t>((o * n + c) * k + i)] = src[(o * ws[1] + c0 + c) * k + i];
  return g.add_constant(unique_tensor_name(g, name), DType::kFloat32, Shape{ws[0], n, ws[2], ws[3]}, out.data());
}

void copy_attr(const Node& from, Node* to, const char* name) {
  if (const Attribute* a = from.find_attr(name)) {
    Attribute c = *a;
    to->attrs.push_back(std::move(c));
  }
}

// The replacement nodes for the Conv at `ci` (empty: no match).
std::vector<Node> rewrite(Graph& g, size_t ci) {
  const TensorUses uses = compute_uses(g);
  const Node conv = g.nodes[ci];
  if (conv.inputs.size() < 2 || conv.outputs.size() != 1 || conv.attr_int("group", 1) != 1 ||
      conv.attr_string("auto_pad", "NOTSET") != "NOTSET")
    return {};
  const int32_t w = conv.inputs[1];
  if (!is_const_f32(g, w) || tensor(g, w).shape.rank != 4) return {};
  const int32_t x = conv.inputs[0];
  const int32_t ki = uses.producer[static_cast<size_t>(x)];
  if (ki < 0 || uses.sole_consumer(x) != static_cast<int32_t>(ci)) return {};
  const Node& concat = g.nodes[static_cast<size_t>(ki)];
  if (concat.op != OpType::kConcat || tensor(g, x).shape.rank != 4) return {};
  const int64_t axis = concat.attr_int("axis", 0);
  if (axis != 1 && axis != -3) return {};

  std::vector<Branch> branches;
  std::vector<int32_t> kept;
  int64_t c0 = 0, kept_c = 0, kept_c0 = -1;
  bool kept_contiguous = true;
  for (int32_t t : concat.inputs) {
    const int64_t ch = tensor(g, t).shape[1];
    if (resize_of_small_map(g, uses, t, ki)) {
      branches.push_back({uses.producer[static_cast<size_t>(t)], c0, ch});
    } else {
      if (kept_c0 < 0) kept_c0 = c0;
      if (c0 != kept_c0 + kept_c) kept_contiguous = false;
      kept.push_back(t);
      kept_c += ch;
    }
    c0 += ch;
  }
  // The kept inputs' channels must be one run of W (true for a PSP head,
  // whose trunk comes first); otherwise W would have to be gathered.
  if (branches.empty() || kept.empty() || !kept_contiguous) return {};
  std::vector<std::vector<float>> scales(branches.size());
  for (size_t i = 0; i < branches.size(); ++i)
    if (!resize_scales(g, g.nodes[static_cast<size_t>(branches[i].resize)], &scales[i])) return {};

  std::vector<Node> out;
  const Shape xs = tensor(g, x).shape;
  int32_t conv_x = kept[0];
  if (kept.size() > 1) {
    Node c;
    c.name = concat.name;
    c.op = OpType::kConcat;
    c.attrs = concat.attrs;
    c.inputs = kept;
    conv_x = g.add_tensor(unique_tensor_name(g, tensor(g, x).name + "_kept"), DType::kFloat32,
                          Shape{xs[0], kept_c, xs[2], xs[3]}, TensorKind::kIntermediate);
    c.outputs = {conv_x};
    out.push_back(std::move(c));
  }
  const Shape ys = tensor(g, conv.outputs[0]).shape;
  int32_t residual = conv.inputs.size() > 3 ? conv.inputs[3] : -1;
  for (size_t i = 0; i < branches.size(); ++i) {
    const Node& r = g.nodes[static_cast<size_t>(branches[i].resize)];
    const Shape rs = tensor(g, r.outputs[0]).shape;
    Node rc;
    rc.name = conv.name + "/resize_conv_" + std::to_string(i);
    rc.op = OpType::kResizeConv;
    const int32_t wi = weight_slice(g, w, branches[i].c0, branches[i].channels, tensor(g, w).name + "_branch");
    rc.inputs = {r.inputs[0], wi, residual};
    for (const char* a : {"mode", "coordinate_transformation_mode", "nearest_mode"}) copy_attr(r, &rc, a);
    rc.set_attr_ints("resize_shape", {rs[2], rs[3]});
    rc.set_attr_floats("resize_scales", scales[i]);
    for (const char* a : {"kernel_shape", "pads", "strides", "dilations"}) copy_attr(conv, &rc, a);
    residual = g.add_tensor(unique_tensor_name(g, rc.name), DType::kFloat32, ys, TensorKind::kIntermediate);
    rc.outputs = {residual};
    out.push_back(std::move(rc));
  }
  Node c = conv;
  c.inputs = {conv_x, weight_slice(g, w, kept_c0, kept_c, tensor(g, w).name + "_kept"),
              conv.inputs.size() > 2 ? conv.inputs[2] : -1, residual};
  out.push_back(std::move(c));
  return out;
}

}  // namespace

Status fuse_resize_conv(Graph& g) {
  std::vector<Node> nodes;
  nodes.reserve(g.nodes.size());
  for (size_t i = 0; i < g.nodes.size(); ++i) {
    std::vector<Node> r = g.nodes[i].op == OpType::kConv ? rewrite(g, i) : std::vector<Node>{};
    if (r.empty()) {
      nodes.push_back(g.nodes[i]);
    } else {
      // The Concat and the Resizes lose their reader; dead-code removal drops them.
      for (Node& n : r) nodes.push_back(std::move(n));
    }
  }
  g.nodes = std::move(nodes);
  return {};
}

}  // namespace synet
