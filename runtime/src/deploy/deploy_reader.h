// Structural loader for .synet deploy files. The file is treated as hostile:
// every offset, count, size, enum and index is checked before use, so a
// truncated, corrupted or malicious file yields an error Status, never a
// crash, a hang or an oversized allocation. Op semantics (does a Conv weight
// fit its input) are left to each op's infer(), which the Model runs after.
#pragma once

#include <cstddef>
#include <span>

#include "graph.h"
#include "synet/status.h"

namespace synet {

struct ParseOptions {
  // CRC-32C over the whole file; reads every byte once.
  bool verify_checksum = true;
  // Constant tensors point into the file, and graph.h promises 64-byte
  // aligned data, so the buffer itself must start 64-byte aligned (an mmap or
  // an aligned allocation).
  bool require_aligned_buffer = true;
};

// Returns a Graph whose constant tensors' `data` point INTO `file` (no copy):
// the caller keeps the bytes alive and unchanged while the Graph is in use.
Expected<Graph> parse_deploy_file(std::span<const std::byte> file, const ParseOptions& opt = {});

// The graph-level checks parse_deploy_file applies after decoding, usable on
// an in-memory graph (e.g. from the importer): tensor fields (dtype, kind,
// rank, dims >= 0, byte size fits), constants have data, unique non-empty
// names, node ops in range, indices in range (-1 only for optional inputs),
// topological order, every non-constant tensor defined exactly once (by one
// node or as a graph input), graph inputs are kInput tensors, outputs valid,
// no duplicate attribute names or metadata keys.
Status validate_graph_structure(const Graph& graph);

}  // namespace synet
