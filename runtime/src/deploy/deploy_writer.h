// Writes a Graph as a .synet deploy file (offline tools only; compiled into
// synet_deploy_writer, not the on-board runtime).
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "graph.h"
#include "synet/status.h"

namespace synet {

struct WriteOptions {
  // Reject a graph the loader would reject (validate_graph_structure) and
  // re-parse the produced bytes, so no tool ever ships an unloadable file.
  // Tests turn it off to produce structurally broken files with valid
  // checksums.
  bool validate = true;
};

Expected<std::vector<std::byte>> serialize_deploy_file(const Graph& graph, const WriteOptions& opt = {});

// Serializes and writes to `path` through a temporary file renamed into
// place, so a crash mid-write never leaves a truncated model under `path`.
Status write_deploy_file(const Graph& graph, const std::string& path, const WriteOptions& opt = {});

}  // namespace synet
