#include "node_eval.h"

#include <algorithm>
#include <memory>

#include "ops/op_def.h"
#include "str_cat.h"

namespace synet {

namespace {

Status with_node(Status s, const NodeView& view) {
  if (s.ok()) return s;
  if (s.message().find(cat("node '", view.node.name, "'")) != std::string::npos) return s;
  return std::move(s).with_context(view.where());
}

std::vector<const TensorInfo*> input_ptrs(const Graph& g, const Node& node) {
  std::vector<const TensorInfo*> ins;
  for (int32_t t : node.inputs) ins.push_back(t < 0 ? nullptr : &g.tensors[static_cast<size_t>(t)]);
  return ins;
}

}  // namespace

Status infer_node(const Graph& g, const Node& node, std::vector<TensorInfo*>& outputs) {
  const OpDef* def = find_op_def(node.op);
  if (def == nullptr || def->infer == nullptr)
    return Unsupported(cat("node '", node.name, "' (op '", op_type_name(node.op), "'): operator not supported"));
  for (TensorInfo* o : outputs) {
    o->dtype = DType::kUndefined;
    o->shape = Shape{};
  }
  std::vector<const TensorInfo*> ins = input_ptrs(g, node);
  NodeView view{node, ins, outputs};
  SYNET_RETURN_IF_ERROR(with_node(def->infer(view), view));
  for (const TensorInfo* o : outputs) {
    if (o->dtype == DType::kUndefined)
      return Internal(cat(view.where(), "shape inference left output '", o->name, "' without a dtype"));
    for (int d = 0; d < o->shape.rank; ++d)
      if (o->shape[d] < 0)
        return Internal(cat(view.where(), "shape inference gave output '", o->name, "' negative dim ",
                            o->shape.to_string()));
  }
  return {};
}

Status fold_node(Graph& g, const Node& node) {
  const OpDef* def = find_op_def(node.op);
  if (def == nullptr || def->create == nullptr)
    return Unsupported(cat("node '", node.name, "' (op '", op_type_name(node.op), "'): operator not supported"));
  std::vector<const TensorInfo*> ins = input_ptrs(g, node);
  std::vector<TensorInfo*> outs;
  for (int32_t t : node.outputs) outs.push_back(&g.tensors[static_cast<size_t>(t)]);
  NodeView view{node, ins, outs};
  auto kernel = def->create(view, KernelConfig{});
  if (!kernel.ok()) return with_node(kernel.status(), view);

  std::vector<TensorRef> in_refs;
  for (const TensorInfo* t : ins) {
    TensorRef r;
    if (t != nullptr) {
      r.dtype = t->dtype;
      r.shape = t->shape;
      // Kernels take mutable pointers; inputs are never written.
      r.data = const_cast<std::byte*>(t->data);
    }
    in_refs.push_back(r);
  }
  std::vector<std::shared_ptr<AlignedBuffer>> bufs;
  std::vector<TensorRef> out_refs;
  for (TensorInfo* t : outs) {
    bufs.push_back(std::make_shared<AlignedBuffer>(t->nbytes()));
    out_refs.push_back(TensorRef{t->dtype, t->shape, bufs.back()->data()});
  }
  size_t scratch_bytes = (*kernel)->scratch_bytes();
  std::unique_ptr<AlignedBuffer> scratch;
  if (scratch_bytes > 0) scratch = std::make_unique<AlignedBuffer>(scratch_bytes);
  KernelArgs args;
  args.inputs = in_refs;
  args.outputs = out_refs;
  args.scratch = scratch ? scratch->data() : nullptr;
  args.pool = nullptr;
  SYNET_RETURN_IF_ERROR(with_node((*kernel)->run(args), view).with_context("while folding constants: "));
  for (size_t k = 0; k < outs.size(); ++k) {
    outs[k]->kind = TensorKind::kConstant;
    outs[k]->data = bufs[k]->data();
    g.storage.push_back(std::move(bufs[k]));
  }
  return {};
}

Status fold_shape_node(Graph& g, const Node& node) {
  const TensorInfo& in = g.tensors[static_cast<size_t>(node.inputs.at(0))];
  TensorInfo& out = g.tensors[static_cast<size_t>(node.outputs.at(0))];
  const int64_t rank = in.shape.rank;
  // Opset-15 start/end slice the dims, clamped like ONNX.
  auto clamp = [rank](int64_t v) { return std::clamp(v < 0 ? v + rank : v, int64_t{0}, rank); };
  int64_t start = clamp(node.attr_int("start", 0));
  int64_t end = clamp(node.attr_int("end", rank));
  int64_t n = std::max<int64_t>(end - start, 0);
  if (out.dtype != DType::kInt64 || out.shape.rank != 1 || out.shape[0] != n)
    return Internal(cat("node '", node.name, "' (Shape): inferred output ", dtype_name(out.dtype), " ",
                        out.shape.to_string(), " disagrees with ", n, " dims"));
  auto buf = std::make_shared<AlignedBuffer>(out.nbytes());
  int64_t* dst = reinterpret_cast<int64_t*>(buf->data());
  for (int64_t i = 0; i < n; ++i) dst[i] = in.shape[static_cast<int>(start + i)];
  out.kind = TensorKind::kConstant;
  out.data = buf->data();
  g.storage.push_back(std::move(buf));
  return {};
}

}  // namespace synet
