// libFuzzer target for the deploy-file loader: any byte string must yield
// either a graph that passes validation and whose constants lie inside the
// buffer, or an error Status; never a crash, hang or huge allocation.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "deploy/deploy_reader.h"
#include "graph.h"
#include "synet/synet.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Aligned like the mmap the Model uses, so the alignment check passes and
  // the structural checks behind it get exercised.
  synet::AlignedBuffer buf(size);
  if (size != 0) std::memcpy(buf.data(), data, size);
  const std::span<const std::byte> file(buf.data(), size);

  synet::ParseOptions opt;
  // Mutations almost never keep the CRC valid; checking it would stop every
  // input at the header. The checksum path runs once on every input anyway.
  opt.verify_checksum = false;
  auto graph = synet::parse_deploy_file(file, opt);
  if (!graph.ok()) {
    if (graph.status().message().empty()) __builtin_trap();
  } else {
    if (!synet::validate_graph_structure(*graph).ok()) __builtin_trap();
    // Touch every constant byte so ASan flags a pointer outside the buffer.
    unsigned sum = 0;
    for (const synet::TensorInfo& t : graph->tensors) {
      if (!t.is_constant()) continue;
      if (t.data < file.data() || t.data + t.nbytes() > file.data() + file.size()) __builtin_trap();
      for (size_t i = 0; i < t.nbytes(); ++i) sum += static_cast<unsigned>(t.data[i]);
    }
    volatile unsigned sink = sum;
    (void)sink;
    // The full load path: every op's infer() must reject what it cannot run,
    // and kernel creation (attribute parsing, planning) must not crash either.
    synet::LoadOptions lopt;
    lopt.verify_checksum = false;
    auto model = synet::Model::from_buffer(file, lopt);
    if (model.ok()) (void)synet::Session::plan_arena(**model);
    else if (model.status().message().empty()) __builtin_trap();
  }
  synet::ParseOptions checked;
  (void)synet::parse_deploy_file(file, checked);
  return 0;
}
