#include <cstdio>
#include <map>

#include "cli.h"
#include "commands.h"
#include "preprocess_spec.h"
#include "graph.h"
#include "model_source.h"
#include "ops/op_def.h"

namespace synet::cli {

namespace {

std::string mb(size_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f MB", static_cast<double>(bytes) / 1e6);
  return buf;
}

}  // namespace

int cmd_inspect(int argc, char** argv) {
  const std::vector<FlagSpec> flags = {
      {"--input", "", true, true, "NAME:SHAPE for an .onnx model with symbolic input dims"},
      {"--summary", "", false, false, "totals only, no per-node table"},
  };
  ParsedArgs args;
  std::string err;
  if (!parse_args(argc, argv, flags, &args, &err)) {
    std::fprintf(stderr, "synet inspect: %s (see --help)\n", err.c_str());
    return 2;
  }
  if (args.has("--help")) {
    std::printf("usage: synet inspect MODEL(.synet|.onnx)\n\nPrints the graph (one line per node: op, name, output\n"
                "shape, MACs), MACs per op type, weight bytes, the planned arena and its lower bound.\n\n%s",
                format_flags(flags).c_str());
    return 0;
  }
  if (args.positional.size() != 1) {
    std::fprintf(stderr, "synet inspect: need exactly one model file (see --help)\n");
    return 2;
  }
  auto model = load_model_any(args.positional[0], args.all("--input"));
  if (!model.ok()) {
    std::fprintf(stderr, "synet inspect: %s\n", model.status().to_string().c_str());
    return 1;
  }
  const Graph& g = (*model)->graph();
  auto plan = Session::plan_arena(**model);
  if (!plan.ok()) {
    std::fprintf(stderr, "synet inspect: %s\n", plan.status().to_string().c_str());
    return 1;
  }

  for (const auto& in : (*model)->inputs())
    std::printf("input  %-24s %s %s\n", in.name.c_str(), dtype_name(in.dtype), in.shape.to_string().c_str());
  for (const auto& out : (*model)->outputs())
    std::printf("output %-24s %s %s\n", out.name.c_str(), dtype_name(out.dtype), out.shape.to_string().c_str());
  // Image models: how frames become the input (the deploy file's block, else the defaults).
  if (auto pre = app::preprocess_from_model(**model); pre.ok())
    std::printf("preprocess %s (%s)\n", pre->describe().c_str(),
                (*model)->metadata("preprocess.mean").empty() && (*model)->metadata("preprocess.scale").empty()
                    ? "defaults"
                    : "from the model");

  std::map<std::string, std::pair<int, uint64_t>> per_op;
  uint64_t total_macs = 0;
  if (!args.has("--summary")) std::printf("\n%5s  %-20s %-36s %-20s %14s\n", "#", "op", "name", "output", "MACs");
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    const Node& node = g.nodes[n];
    uint64_t macs = node_macs(g, node);
    total_macs += macs;
    auto& agg = per_op[op_type_name(node.op)];
    agg.first++;
    agg.second += macs;
    if (args.has("--summary")) continue;
    std::string op = op_type_name(node.op);
    if (node.op == OpType::kConv) {
      std::string act = node.attr_string("activation", "");
      if (node.inputs.size() > 3 && node.inputs[3] >= 0) op += "+Add";
      if (!act.empty()) op += "+" + act;
    }
    const TensorInfo& out = g.tensors[static_cast<size_t>(node.outputs.at(0))];
    std::printf("%5zu  %-20s %-36.36s %-20s %14llu\n", n, op.c_str(), node.name.c_str(), out.shape.to_string().c_str(),
                static_cast<unsigned long long>(macs));
  }
  std::printf("\nper op type:\n");
  for (const auto& [name, agg] : per_op)
    std::printf("  %-20s %4d nodes %16llu MACs (%5.1f %%)\n", name.c_str(), agg.first,
                static_cast<unsigned long long>(agg.second),
                total_macs ? 100.0 * static_cast<double>(agg.second) / static_cast<double>(total_macs) : 0.0);
  std::printf("\nnodes         %zu\n", g.nodes.size());
  std::printf("MACs          %llu (%.3f G)\n", static_cast<unsigned long long>(total_macs),
              static_cast<double>(total_macs) / 1e9);
  std::printf("weight bytes  %zu (%s)\n", (*model)->weight_bytes(), mb((*model)->weight_bytes()).c_str());
  std::printf("arena bytes   %zu (%s)\n", plan->arena_bytes, mb(plan->arena_bytes).c_str());
  std::printf("lower bound   %zu (%s)\n", plan->lower_bound_bytes, mb(plan->lower_bound_bytes).c_str());
  std::printf("arena / bound %.3f\n", plan->lower_bound_bytes
                                          ? static_cast<double>(plan->arena_bytes) / static_cast<double>(plan->lower_bound_bytes)
                                          : 1.0);
  return 0;
}

}  // namespace synet::cli
