#include "onnx_import.h"

#include <fstream>
#include <vector>

#include "onnx_graph_builder.h"
#include "onnx_model.h"
#include "passes.h"
#include "str_cat.h"

namespace synet {

namespace {

std::string join_names(const Graph& g, const std::vector<int32_t>& ids) {
  std::string s;
  for (int32_t t : ids) s += cat(s.empty() ? "" : ",", g.tensors[static_cast<size_t>(t)].name);
  return s;
}

// The file's concrete output dims must agree with ours, unless the user
// changed input shapes (then the file's dims are stale by design).
Status check_declared_outputs(const BuiltGraph& b, const ImportOptions& options) {
  if (!options.input_shapes.empty()) return {};
  for (size_t i = 0; i < b.graph.outputs.size(); ++i) {
    const auto& decl = b.declared_output_shapes[i];
    const TensorInfo& t = b.graph.tensors[static_cast<size_t>(b.graph.outputs[i])];
    if (decl && *decl != t.shape)
      return InvalidModel(cat("graph output '", t.name, "': the model declares shape ", decl->to_string(),
                              " but the graph computes ", t.shape.to_string()));
  }
  return {};
}

Expected<Graph> import_model(std::span<const std::byte> bytes, const ImportOptions& options,
                             const std::string& base_dir, const std::string& source) {
  SYNET_ASSIGN_OR_RETURN(auto model, parse_onnx_model(bytes));
  SYNET_ASSIGN_OR_RETURN(int64_t opset, check_onnx_header(*model));
  SYNET_ASSIGN_OR_RETURN(BuiltGraph built, build_graph(*model, opset, options, base_dir));
  Graph& g = built.graph;
  // Op semantics differ between opsets, so every op error says which one.
  SYNET_RETURN_IF_ERROR(resolve_shapes_and_fold(g).with_context(cat("(ONNX opset ", opset, ") ")));
  SYNET_RETURN_IF_ERROR(check_declared_outputs(built, options));
  SYNET_RETURN_IF_ERROR(remove_identity(g));
  if (options.fold_batchnorm) SYNET_RETURN_IF_ERROR(fold_batchnorm(g));
  if (options.fuse) {
    SYNET_RETURN_IF_ERROR(fuse_layernorm(g));
    SYNET_RETURN_IF_ERROR(fuse_gelu(g));
    SYNET_RETURN_IF_ERROR(fuse_attention(g));
    SYNET_RETURN_IF_ERROR(attention_token_major(g));
    SYNET_RETURN_IF_ERROR(fuse_matmul_bias(g));
    if (options.split_linear_outputs) SYNET_RETURN_IF_ERROR(split_linear_outputs(g));
    if (options.fuse_linear_residual) SYNET_RETURN_IF_ERROR(fuse_linear_residual(g));
    SYNET_RETURN_IF_ERROR(fuse_hardswish(g));
    SYNET_RETURN_IF_ERROR(fuse_conv_activation(g));
    SYNET_RETURN_IF_ERROR(fuse_resize_conv(g));
  }
  SYNET_RETURN_IF_ERROR(eliminate_dead_code(g));
  SYNET_RETURN_IF_ERROR(check_graph(g).with_context("importer produced an invalid graph (a SyNeT-RT bug): "));

  std::string producer = model->producer_name();
  if (!model->producer_version().empty()) producer += " " + model->producer_version();
  g.metadata.emplace_back("producer", producer);
  g.metadata.emplace_back("onnx_ir_version", std::to_string(model->ir_version()));
  g.metadata.emplace_back("onnx_opset", std::to_string(opset));
  g.metadata.emplace_back("source", source);
  g.metadata.emplace_back("inputs", join_names(g, g.inputs));
  g.metadata.emplace_back("outputs", join_names(g, g.outputs));
  // The exporter's preprocessing block (metadata_props "preprocess.*") travels
  // into the deploy file, so inference and calibration prepare images the
  // way the model was trained; apps/common/preprocess_spec checks the values.
  for (const auto& prop : model->metadata_props())
    if (prop.key().rfind("preprocess.", 0) == 0) g.metadata.emplace_back(prop.key(), prop.value());
  return std::move(built.graph);
}

}  // namespace

Expected<Graph> import_onnx_bytes(std::span<const std::byte> bytes, const ImportOptions& options) {
  return import_model(bytes, options, "", "<memory>");
}

Expected<Graph> import_onnx_file(const std::string& path, const ImportOptions& options) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) return IoError(cat("cannot open ONNX file '", path, "'"));
  const std::streamoff size = f.tellg();
  if (size < 0) return IoError(cat("cannot read ONNX file '", path, "'"));
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(bytes.data()), size);
  if (!f) return IoError(cat("reading ONNX file '", path, "' failed"));
  const size_t slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : path.substr(0, slash == 0 ? 1 : slash);
  const std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
  auto g = import_model(bytes, options, dir, file);
  if (!g.ok()) return Status(g.status().code(), cat(path, ": ", g.status().message()));
  return g;
}

}  // namespace synet
