// SyNeT-RT public C++ API.
//
//   auto model = synet::Model::load("lort.synet");            // mmap, verify
//   if (!model) { std::cerr << model.status().to_string(); }
//   synet::SessionOptions opt; opt.num_threads = 2;
//   auto session = synet::Session::create(*model, opt);       // plans the arena
//   auto in = (*session)->input("image");                      // arena-backed view
//   fill(in->data<float>(), in->numel());
//   synet::Status st = (*session)->run();                     // no heap allocation
//   auto out = (*session)->output("score");
//
// Ownership: a Model is immutable and shared (std::shared_ptr) by any number
// of Sessions; when loaded from a file its weights stay in the read-only
// mapping. A Session owns its arena (or borrows a caller-supplied one), its
// worker threads and its kernels. A Session is not thread-safe: one run() at a
// time; use one Session per thread for concurrency.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet {

struct Graph;  // internal representation (runtime/src/graph.h)

struct TensorDesc {
  std::string name;
  DType dtype = DType::kUndefined;
  Shape shape;
  size_t nbytes() const { return static_cast<size_t>(shape.numel()) * dtype_size(dtype); }
};

struct LoadOptions {
  // Verify the whole-file checksum (reads every byte once). Turn off only
  // when the file's integrity is established another way.
  bool verify_checksum = true;
};

class Model {
 public:
  // Maps a .synet deploy file read-only; weights are used in place.
  static Expected<std::shared_ptr<const Model>> load(const std::string& path,
                                                     const LoadOptions& options = {});
  // Parses a deploy file already in memory. No copy: `bytes` must stay valid
  // and unchanged for the Model's lifetime, and start 64-byte aligned.
  static Expected<std::shared_ptr<const Model>> from_buffer(std::span<const std::byte> bytes,
                                                            const LoadOptions& options = {});
  // Wraps an in-memory graph (from the ONNX importer); verified like a file.
  static Expected<std::shared_ptr<const Model>> from_graph(Graph graph);

  ~Model();
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  const std::vector<TensorDesc>& inputs() const;
  const std::vector<TensorDesc>& outputs() const;
  size_t weight_bytes() const;  // bytes of constant tensors
  std::string_view metadata(std::string_view key) const;  // "" if absent
  const Graph& graph() const;

  struct Impl;

 private:
  friend struct ModelFactory;
  explicit Model(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

struct SessionOptions {
  // Threads that run kernels, counting the caller of run(). >= 1.
  int num_threads = 1;
  // Optional caller-owned arena (e.g. a static buffer on a board). Must be at
  // least Session::required_arena_bytes() and 64-byte aligned; it must outlive
  // the Session. Empty: the Session allocates its arena once at creation.
  std::span<std::byte> arena;
  // Kernel set: "" picks the best this CPU supports (or $SYNET_ISA when set);
  // "scalar" | "avx2" | "avx512" | "neon" forces one. A set the CPU cannot
  // run is an error (kUnsupportedHardware), never a crash.
  std::string isa;
};

// A typed view of a tensor's memory.
struct TensorView {
  DType dtype = DType::kUndefined;
  Shape shape;
  void* ptr = nullptr;
  template <class T>
  T* data() const { return static_cast<T*>(ptr); }
  int64_t numel() const { return shape.numel(); }
  size_t nbytes() const { return static_cast<size_t>(numel()) * dtype_size(dtype); }
};

// Memory plan summary (for `synet inspect` and sizing a static arena).
struct ArenaPlan {
  size_t arena_bytes = 0;        // what a session needs
  size_t lower_bound_bytes = 0;  // max over steps of live tensor bytes
  size_t scratch_bytes = 0;      // largest per-op scratch (included above)
};

class Session {
 public:
  static Expected<std::unique_ptr<Session>> create(std::shared_ptr<const Model> model,
                                                   const SessionOptions& options = {});
  // The arena size a session of `model` with `options` needs (no allocation
  // of it; options.arena is ignored). The thread count and the kernel set
  // matter: kernels plan per-thread scratch.
  static Expected<ArenaPlan> plan_arena(const Model& model, const SessionOptions& options = {});

  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  // Views into the arena (or the bound external buffer). Stable until the
  // next bind_*() call for that name.
  Expected<TensorView> input(std::string_view name) const;
  Expected<TensorView> output(std::string_view name) const;
  // Zero-copy binding of caller memory for a graph input or output. `nbytes`
  // must equal the tensor's size; the memory must stay valid while in use.
  Status bind_input(std::string_view name, const void* data, size_t nbytes);
  Status bind_output(std::string_view name, void* data, size_t nbytes);

  // Executes the graph. Never allocates on the heap, never throws.
  Status run();

  const Model& model() const;
  const ArenaPlan& arena_plan() const;
  int num_threads() const;
  // Name of the kernel set in use ("scalar", "avx2", "avx512", "neon").
  const char* isa() const;

  // Per-node wall time of the last run(), in nanoseconds (for profiles).
  std::span<const int64_t> node_times_ns() const;
  void set_profiling(bool enabled);

  struct Impl;

 private:
  friend struct SessionFactory;
  explicit Session(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace synet
