// The operator interface. Every runtime op has one OpDef:
//  - infer():  validates attributes, input dtypes/shapes (and constant inputs
//              such as Reshape's shape), and writes the outputs' dtype and
//              shape. Used by the ONNX importer to resolve shapes and by the
//              loader to verify that a deploy file is self-consistent, so it
//              must reject anything a kernel cannot run safely.
//  - create(): builds the Kernel that will execute the node: parses attributes
//              once, picks an implementation (reference now; optimized FP32
//              and INT8 kernels slot in here per op), packs weights. Runs at
//              session creation; may allocate.
//  - macs():   multiply-accumulates for one run (0 for data movement), for
//              `synet inspect` and profiles.
// Kernel::run() executes one node. It must not allocate, throw or block on
// anything but the thread pool; it returns an error only for data-driven
// problems (an out-of-range Gather index, say).
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "graph.h"
#include "platform/cpu_features.h"
#include "synet/status.h"

namespace synet {

class ThreadPool;

// A node together with its input and output tensor descriptions. Absent
// optional inputs are nullptr. In infer(), outputs are writable; the caller
// has already created them with kUndefined dtype.
struct NodeView {
  const Node& node;
  std::span<const TensorInfo* const> inputs;
  std::span<TensorInfo* const> outputs;

  size_t num_inputs() const { return inputs.size(); }
  // nullptr when index is past the end or the optional input is absent.
  const TensorInfo* input(size_t i) const { return i < inputs.size() ? inputs[i] : nullptr; }
  // "node 'Conv_12' (Conv): " for error messages.
  std::string where() const;
};

// A tensor as a kernel sees it at run time.
struct TensorRef {
  DType dtype = DType::kUndefined;
  Shape shape;
  void* data = nullptr;  // nullptr for an absent optional input
  template <class T>
  T* as() const { return static_cast<T*>(data); }
  int64_t numel() const { return shape.numel(); }
  bool present() const { return data != nullptr; }
};

struct KernelArgs {
  std::span<const TensorRef> inputs;
  std::span<const TensorRef> outputs;
  void* scratch = nullptr;  // scratch_bytes() bytes, 64-byte aligned, per run
  ThreadPool* pool = nullptr;
};

class Kernel {
 public:
  virtual ~Kernel() = default;
  // Bytes of per-run scratch this kernel needs (planned into the arena).
  virtual size_t scratch_bytes() const { return 0; }
  // Short name of the implementation, e.g. "conv_f32_ref", for profiles.
  virtual const char* name() const = 0;
  virtual Status run(const KernelArgs& args) = 0;
};

// Options that influence kernel selection (the FP32/INT8 issues extend this).
struct KernelConfig {
  int num_threads = 1;
  // The kernel set to use: the session resolves it from SessionOptions,
  // SYNET_ISA and the CPU. kScalar selects the reference kernels.
  IsaLevel isa = IsaLevel::kScalar;
  // Never null when set by a session; kernels read cache sizes from it.
  const CpuFeatures* cpu = nullptr;
};

struct OpDef {
  OpType type;
  Status (*infer)(const NodeView& node);
  Expected<std::unique_ptr<Kernel>> (*create)(const NodeView& node, const KernelConfig& config);
  uint64_t (*macs)(const NodeView& node);  // may be nullptr: 0 MACs
  // True when output 0 may share input 0's memory (elementwise ops that read
  // each element before writing it at the same index, same byte size).
  bool inplace_ok;
  // True when output 0 is a pure reinterpretation of input 0's bytes
  // (Reshape, Flatten, Squeeze, Unsqueeze, Identity): the planner aliases it.
  bool is_view;
};

// nullptr for an OpType with no definition.
const OpDef* find_op_def(OpType op);

// Multiply-accumulates of one run of `node` in `graph` (0 when the op does not
// count them), for `synet inspect` and profiles.
uint64_t node_macs(const Graph& graph, const Node& node);

// Each table lists the OpDefs implemented in one group of files; find_op_def
// searches them all. New groups add a function here and in op_registry.cpp.
std::span<const OpDef> compute_op_defs();   // conv, pooling, matmul, norm, reduce, resize, softmax
std::span<const OpDef> tensor_op_defs();    // elementwise, activations, data movement, shape glue

}  // namespace synet
