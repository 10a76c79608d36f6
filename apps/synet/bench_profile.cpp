#include "bench_profile.h"

#include <algorithm>
#include <map>

#include "bench_stats.h"
#include "graph.h"
#include "ops/op_def.h"

namespace synet::cli {

namespace {

struct TypeTotal {
  int nodes = 0;
  double ms = 0;
  uint64_t macs = 0;
};

// Per op type, slowest first.
std::vector<std::pair<std::string, TypeTotal>> type_totals(const Profile& p) {
  std::map<std::string, TypeTotal> by_type;
  for (const auto& n : p.nodes) {
    auto& t = by_type[p.labels[n.index].type];
    t.nodes++;
    t.ms += n.ms;
    t.macs += p.labels[n.index].macs;
  }
  std::vector<std::pair<std::string, TypeTotal>> v(by_type.begin(), by_type.end());
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second.ms > b.second.ms; });
  return v;
}

std::vector<NodeProfile> sorted_by_time(const Profile& p) {
  std::vector<NodeProfile> v = p.nodes;
  std::stable_sort(v.begin(), v.end(), [](const NodeProfile& a, const NodeProfile& b) { return a.ms > b.ms; });
  return v;
}

double share(double ms, double total) { return total > 0 ? 100.0 * ms / total : 0.0; }

}  // namespace

double gflops(uint64_t macs, double ms) { return ms > 0 ? 2.0 * static_cast<double>(macs) / (ms * 1e6) : 0.0; }

std::vector<NodeLabel> label_nodes(const Graph& g) {
  std::vector<NodeLabel> labels;
  labels.reserve(g.nodes.size());
  for (const Node& node : g.nodes) {
    NodeLabel l;
    l.type = op_type_name(node.op);
    l.op = l.type;
    if (node.op == OpType::kConv) {
      std::string act = node.attr_string("activation", "");
      if (node.inputs.size() > 3 && node.inputs[3] >= 0) l.op += "+Add";
      if (!act.empty()) l.op += "+" + act;
    }
    l.name = node.name;
    l.macs = node_macs(g, node);
    labels.push_back(std::move(l));
  }
  return labels;
}

Profile make_profile(const Graph& g, const std::vector<std::vector<int64_t>>& runs) {
  Profile p;
  p.labels = label_nodes(g);
  p.runs = runs.size();
  p.nodes.resize(p.labels.size());
  for (size_t n = 0; n < p.nodes.size(); ++n) {
    p.nodes[n].index = n;
    double sum_ns = 0;
    for (const auto& r : runs) sum_ns += n < r.size() ? static_cast<double>(r[n]) : 0.0;
    p.nodes[n].ms = runs.empty() ? 0.0 : sum_ns / static_cast<double>(runs.size()) / 1e6;
    p.total_ms += p.nodes[n].ms;
    p.total_macs += p.labels[n].macs;
  }
  return p;
}

void print_profile(const Profile& p, std::FILE* f) {
  std::fprintf(f, "\nper-op profile (mean of %zu runs, slowest first; total %.3f ms in kernels, %.3f GMACs)\n",
               p.runs, p.total_ms, static_cast<double>(p.total_macs) / 1e9);
  std::fprintf(f, "%5s  %-20s %-36s %10s %7s %14s %9s\n", "#", "op", "name", "ms", "share", "MACs", "GFLOP/s");
  for (const auto& n : sorted_by_time(p)) {
    const NodeLabel& l = p.labels[n.index];
    std::fprintf(f, "%5zu  %-20.20s %-36.36s %10.3f %6.1f%% %14llu %9.2f\n", n.index, l.op.c_str(), l.name.c_str(),
                 n.ms, share(n.ms, p.total_ms), static_cast<unsigned long long>(l.macs), gflops(l.macs, n.ms));
  }
  std::fprintf(f, "\nper op type:\n");
  std::fprintf(f, "  %-20s %6s %10s %7s %16s %9s\n", "op", "nodes", "ms", "share", "MACs", "GFLOP/s");
  for (const auto& [type, t] : type_totals(p))
    std::fprintf(f, "  %-20s %6d %10.3f %6.1f%% %16llu %9.2f\n", type.c_str(), t.nodes, t.ms, share(t.ms, p.total_ms),
                 static_cast<unsigned long long>(t.macs), gflops(t.macs, t.ms));
}

std::string profile_json(const Profile& p) {
  std::string s = "{\"runs\":" + std::to_string(p.runs) + ",\"total_ms\":" + json_number(p.total_ms) +
                  ",\"total_macs\":" + std::to_string(p.total_macs) + ",\"nodes\":[";
  bool first = true;
  for (const auto& n : sorted_by_time(p)) {
    const NodeLabel& l = p.labels[n.index];
    s += first ? "" : ",";
    first = false;
    s += "{\"index\":" + std::to_string(n.index) + ",\"op\":" + json_string(l.op) + ",\"name\":" +
         json_string(l.name) + ",\"ms\":" + json_number(n.ms) + ",\"share\":" +
         json_number(share(n.ms, p.total_ms) / 100.0) + ",\"macs\":" + std::to_string(l.macs) +
         ",\"gflops\":" + json_number(gflops(l.macs, n.ms)) + "}";
  }
  s += "],\"op_types\":[";
  first = true;
  for (const auto& [type, t] : type_totals(p)) {
    s += first ? "" : ",";
    first = false;
    s += "{\"op\":" + json_string(type) + ",\"nodes\":" + std::to_string(t.nodes) + ",\"ms\":" + json_number(t.ms) +
         ",\"share\":" + json_number(share(t.ms, p.total_ms) / 100.0) + ",\"macs\":" + std::to_string(t.macs) +
         ",\"gflops\":" + json_number(gflops(t.macs, t.ms)) + "}";
  }
  return s + "]}";
}

}  // namespace synet::cli
