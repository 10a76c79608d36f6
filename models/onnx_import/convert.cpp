#include "convert.h"

#include <map>

#include "deploy/deploy_writer.h"
#include "str_cat.h"

namespace synet {

namespace {
std::string describe(const Graph& g, const std::vector<int32_t>& ids) {
  std::string s;
  for (int32_t t : ids) {
    const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
    s += cat("  ", ti.name, ": ", dtype_name(ti.dtype), " ", ti.shape.to_string(), "\n");
  }
  return s;
}
}  // namespace

std::string graph_summary(const Graph& g) {
  size_t weights = 0;
  size_t constants = 0;
  for (const TensorInfo& t : g.tensors) {
    if (!t.is_constant()) continue;
    ++constants;
    weights += t.nbytes();
  }
  std::map<std::string, int> ops;
  for (const Node& n : g.nodes) ++ops[op_type_name(n.op)];
  std::string op_list;
  for (const auto& [name, count] : ops) op_list += cat(op_list.empty() ? "" : ", ", name, " x", count);
  return cat(g.nodes.size(), " nodes (", op_list, ")\n", constants, " constants, ",
             static_cast<double>(weights) / 1e6, " MB\ninputs:\n", describe(g, g.inputs), "outputs:\n",
             describe(g, g.outputs));
}

Status convert_onnx_to_synet(const std::string& onnx_path, const std::string& out_path,
                             const ImportOptions& options, std::string* summary) {
  SYNET_ASSIGN_OR_RETURN(Graph g, import_onnx_file(onnx_path, options));
  SYNET_RETURN_IF_ERROR(write_deploy_file(g, out_path));
  if (summary != nullptr) *summary = cat("wrote ", out_path, ": ", graph_summary(g));
  return {};
}

}  // namespace synet
