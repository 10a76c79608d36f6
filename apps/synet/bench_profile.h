// Per-op profile of a model from Session::node_times_ns() over several runs:
// time, share of the run, MACs (OpDef::macs) and the GFLOP/s they imply.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>
#include <vector>

namespace synet {
struct Graph;
}

namespace synet::cli {

// What a profile line says about a node, independent of timing.
struct NodeLabel {
  std::string op;    // "Conv+Add+relu" for fused convolutions, as `synet inspect` prints
  std::string type;  // plain op type, for the per-type totals
  std::string name;
  uint64_t macs = 0;
};
std::vector<NodeLabel> label_nodes(const Graph& g);

struct NodeProfile {
  size_t index = 0;  // position in execution order
  double ms = 0;     // mean over the profiled runs
};

struct Profile {
  std::vector<NodeLabel> labels;    // by node index
  std::vector<NodeProfile> nodes;   // by node index
  size_t runs = 0;
  double total_ms = 0;              // sum of node means (excludes the gaps between nodes)
  uint64_t total_macs = 0;
};

// `runs[r][n]` is node n's time in profiled run r (nanoseconds).
Profile make_profile(const Graph& g, const std::vector<std::vector<int64_t>>& runs);

// The per-op table sorted by time (slowest first), then totals per op type.
void print_profile(const Profile& p, std::FILE* f);
// {"runs":..,"total_ms":..,"nodes":[...],"op_types":[...]}
std::string profile_json(const Profile& p);

// GFLOP/s for `macs` multiply-accumulates (2 flops each) in `ms`; 0 if ms is 0.
double gflops(uint64_t macs, double ms);

}  // namespace synet::cli
