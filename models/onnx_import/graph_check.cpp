#include <vector>

#include "node_eval.h"
#include "passes.h"
#include "str_cat.h"

namespace synet {

Status check_graph(const Graph& g) {
  const size_t nt = g.tensors.size();
  auto valid = [nt](int32_t t) { return t >= 0 && static_cast<size_t>(t) < nt; };
  std::vector<uint8_t> available(nt, 0);
  for (size_t t = 0; t < nt; ++t) {
    const TensorInfo& ti = g.tensors[t];
    if (ti.is_constant()) {
      if (ti.data == nullptr) return Internal(cat("constant '", ti.name, "' has no data"));
      available[t] = 1;
    }
    if (ti.dtype == DType::kUndefined) return Internal(cat("tensor '", ti.name, "' has no dtype"));
  }
  for (int32_t t : g.inputs) {
    if (!valid(t) || g.tensors[static_cast<size_t>(t)].kind != TensorKind::kInput)
      return Internal(cat("graph input index ", t, " is not an input tensor"));
    available[static_cast<size_t>(t)] = 1;
  }
  std::vector<uint8_t> produced(nt, 0);
  for (const Node& n : g.nodes) {
    for (int32_t t : n.inputs) {
      if (t == -1) continue;
      if (!valid(t)) return Internal(cat("node '", n.name, "': input index ", t, " out of range"));
      if (!available[static_cast<size_t>(t)])
        return Internal(cat("node '", n.name, "': input '", g.tensors[static_cast<size_t>(t)].name,
                            "' is used before it is produced"));
    }
    std::vector<TensorInfo> copies;
    for (int32_t t : n.outputs) {
      if (!valid(t)) return Internal(cat("node '", n.name, "': output index ", t, " out of range"));
      const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
      if (produced[static_cast<size_t>(t)] || ti.kind != TensorKind::kIntermediate)
        return Internal(cat("node '", n.name, "': output '", ti.name,
                            "' is produced twice or is an input/constant"));
      produced[static_cast<size_t>(t)] = 1;
      copies.push_back(ti);
    }
    std::vector<TensorInfo*> outs;
    for (TensorInfo& c : copies) outs.push_back(&c);
    SYNET_RETURN_IF_ERROR(infer_node(g, n, outs));
    for (size_t k = 0; k < copies.size(); ++k) {
      const TensorInfo& ti = g.tensors[static_cast<size_t>(n.outputs[k])];
      if (copies[k].dtype != ti.dtype || copies[k].shape != ti.shape)
        return Internal(cat("node '", n.name, "': output '", ti.name, "' is recorded as ", dtype_name(ti.dtype), " ",
                            ti.shape.to_string(), " but infers as ", dtype_name(copies[k].dtype), " ",
                            copies[k].shape.to_string()));
      available[static_cast<size_t>(n.outputs[k])] = 1;
    }
  }
  for (int32_t t : g.outputs)
    if (!valid(t) || !available[static_cast<size_t>(t)])
      return Internal(cat("graph output index ", t, " is never produced"));
  return {};
}

}  // namespace synet
