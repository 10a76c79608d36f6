// The `--input NAME:1x3x240x320` syntax of `synet convert`.
#include <charconv>
#include <string>

#include "onnx_import.h"
#include "str_cat.h"

namespace synet {

namespace {

constexpr const char* kSyntaxHint = "expected NAME:DIMS such as image:1x3x240x320";

Status parse_one(std::string_view arg, ImportOptions* options) {
  size_t colon = arg.rfind(':');
  if (colon == std::string_view::npos || colon == 0 || colon + 1 == arg.size())
    return InvalidArgument(cat("input shape '", arg, "': ", kSyntaxHint));
  std::string_view name = arg.substr(0, colon);
  std::string_view dims = arg.substr(colon + 1);
  Shape shape;
  while (!dims.empty()) {
    size_t x = dims.find('x');
    std::string_view tok = dims.substr(0, x);
    int64_t v = 0;
    auto [ptr, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || ec != std::errc() || ptr != tok.data() + tok.size() || v <= 0)
      return InvalidArgument(cat("input shape '", arg, "': dim '", tok,
                                 "' is not a positive integer; ", kSyntaxHint));
    if (shape.rank == kMaxRank)
      return InvalidArgument(cat("input shape '", arg, "': more than ", kMaxRank, " dims"));
    shape[shape.rank++] = v;
    if (x == std::string_view::npos) break;
    dims.remove_prefix(x + 1);
    if (dims.empty()) return InvalidArgument(cat("input shape '", arg, "': trailing 'x'; ", kSyntaxHint));
  }
  for (const auto& [n, s] : options->input_shapes)
    if (n == name) return InvalidArgument(cat("input '", name, "' given twice"));
  options->input_shapes.emplace_back(std::string(name), shape);
  return {};
}

}  // namespace

Status parse_input_shape_arg(std::string_view arg, ImportOptions* options) {
  while (true) {
    size_t comma = arg.find(',');
    SYNET_RETURN_IF_ERROR(parse_one(arg.substr(0, comma), options));
    if (comma == std::string_view::npos) return {};
    arg.remove_prefix(comma + 1);
  }
}

Expected<ImportOptions> parse_input_shape_args(std::span<const std::string> args) {
  ImportOptions options;
  for (const std::string& a : args) SYNET_RETURN_IF_ERROR(parse_input_shape_arg(a, &options));
  return options;
}

}  // namespace synet
