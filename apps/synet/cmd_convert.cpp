#include <algorithm>
#include <cstdio>

#include "cli.h"
#include "commands.h"
#include "deploy/deploy_writer.h"
#include "onnx_import.h"
#include "preprocess_spec.h"

namespace synet::cli {

int cmd_convert(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--output", "-o", true, false, "the .synet file to write (required)"},
      {"--input", "", true, true, "NAME:1x3x240x320 fixes an input's shape (needed when the ONNX shape is symbolic)"},
      {"--no-fuse", "", false, false, "keep Conv/Add/Relu, LayerNorm and GELU patterns unfused"},
      {"--no-fold-bn", "", false, false, "keep BatchNormalization as its own op"},
      {"--preprocess", "", true, true,
       "KEY=VALUE sets the preprocessing block (size, resize, channels, scale, mean, std, pad), e.g. "
       "mean=0.5,0.5,0.5; overrides the ONNX model's preprocess.* metadata"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet convert: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet convert MODEL.onnx -o MODEL.synet [--input NAME:SHAPE]...\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1 || !args.has("--output")) {
    std::fprintf(stderr, "synet convert: need exactly one MODEL.onnx and -o OUT.synet (see --help)\n");
    return 2;
  }
  auto options = parse_input_shape_args(args.all("--input"));
  if (!options.ok()) {
    std::fprintf(stderr, "synet convert: %s\n", options.status().to_string().c_str());
    return 2;
  }
  options->fuse = !args.has("--no-fuse");
  options->fold_batchnorm = !args.has("--no-fold-bn");
  auto graph = import_onnx_file(args.positional[0], *options);
  if (!graph.ok()) {
    std::fprintf(stderr, "synet convert: %s\n", graph.status().to_string().c_str());
    return 1;
  }
  // The preprocessing block: the ONNX metadata's, then the command line's,
  // checked here so a bad value fails the conversion, not the robot.
  std::vector<std::pair<std::string, std::string>> pre;
  for (const auto& [k, v] : graph->metadata)
    if (k.rfind("preprocess.", 0) == 0) pre.emplace_back(k, v);
  for (const std::string& kv : args.all("--preprocess")) {
    const size_t eq = kv.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "synet convert: --preprocess '%s': expected KEY=VALUE\n", kv.c_str());
      return 2;
    }
    pre.emplace_back("preprocess." + kv.substr(0, eq), kv.substr(eq + 1));
  }
  if (auto checked = app::preprocess_from_metadata(pre, app::PreprocessSpec{}); !checked.ok()) {
    std::fprintf(stderr, "synet convert: %s\n", checked.status().to_string().c_str());
    return 2;
  }
  for (const auto& [k, v] : pre) {
    auto it = std::find_if(graph->metadata.begin(), graph->metadata.end(), [&](const auto& m) { return m.first == k; });
    if (it != graph->metadata.end())
      it->second = v;
    else
      graph->metadata.emplace_back(k, v);
  }
  const std::string out = args.get("--output");
  Status st = write_deploy_file(*graph, out);
  if (!st.ok()) {
    std::fprintf(stderr, "synet convert: %s\n", st.to_string().c_str());
    return 1;
  }
  size_t weights = 0;
  for (const auto& t : graph->tensors)
    if (t.is_constant()) weights += t.nbytes();
  std::printf("wrote %s: %zu nodes, %zu tensors, %.2f MB of weights\n", out.c_str(), graph->nodes.size(),
              graph->tensors.size(), static_cast<double>(weights) / 1e6);
  return 0;
}

}  // namespace synet::cli
