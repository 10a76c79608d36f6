#include "model_source.h"

#include "onnx_import.h"

namespace synet::cli {

namespace {
bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}
}  // namespace

Expected<std::shared_ptr<const Model>> load_model_any(const std::string& path,
                                                      const std::vector<std::string>& input_shapes,
                                                      bool fuse_linear_layers) {
  if (ends_with(path, ".onnx")) {
    SYNET_ASSIGN_OR_RETURN(ImportOptions options, parse_input_shape_args(input_shapes));
    options.split_linear_outputs = fuse_linear_layers;
    options.fuse_linear_residual = fuse_linear_layers;
    SYNET_ASSIGN_OR_RETURN(Graph graph, import_onnx_file(path, options));
    return Model::from_graph(std::move(graph));
  }
  if (!input_shapes.empty())
    return InvalidArgument("--input NAME:SHAPE applies to .onnx models only; a .synet file has fixed shapes");
  return Model::load(path);
}

}  // namespace synet::cli
