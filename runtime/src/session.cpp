// Session: kernels created and weights packed once, the arena planned and
// allocated (or borrowed) once, worker threads started once. run() walks the
// nodes in order with precomputed argument tables: no allocation, no lookup.
#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>

#include "memory_planner.h"
#include "model_impl.h"
#include "ops/op_def.h"
#include "platform/cpu_features.h"
#include "str_cat.h"
#include "thread_pool.h"

namespace synet {

struct Session::Impl {
  std::shared_ptr<const Model> model;
  ArenaPlan summary;
  MemoryPlan plan;
  std::unique_ptr<AlignedBuffer> owned_arena;
  std::byte* arena = nullptr;
  std::vector<std::unique_ptr<Kernel>> kernels;
  // Where each buffer lives now: arena + offset, or caller memory once bound.
  std::vector<std::byte*> buffer_ptr;
  // Argument tables: node n's inputs are refs[ref_begin[n] ..), then outputs.
  std::vector<TensorRef> refs;
  std::vector<size_t> ref_begin;
  std::vector<void*> scratch;
  std::unique_ptr<ThreadPool> pool;
  bool profiling = false;
  IsaLevel isa = IsaLevel::kScalar;
  std::vector<int64_t> node_times_ns;

  const Graph& graph() const { return model->graph(); }
  void* tensor_data(int32_t t) const {
    const TensorInfo& ti = graph().tensors[static_cast<size_t>(t)];
    if (ti.is_constant()) return const_cast<std::byte*>(ti.data);  // kernels treat inputs as const
    return buffer_ptr[static_cast<size_t>(plan.tensor_buffer[static_cast<size_t>(t)])];
  }
  void rebuild_refs();
  Expected<int32_t> find_io(std::string_view name, bool input) const;
};

struct SessionFactory {
  static std::unique_ptr<Session> make(std::unique_ptr<Session::Impl> impl) {
    return std::unique_ptr<Session>(new Session(std::move(impl)));
  }
};

void Session::Impl::rebuild_refs() {
  const Graph& g = graph();
  refs.clear();
  ref_begin.clear();
  for (const Node& node : g.nodes) {
    ref_begin.push_back(refs.size());
    for (int32_t t : node.inputs) {
      TensorRef r;
      if (t >= 0) {
        const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
        r.dtype = ti.dtype;
        r.shape = ti.shape;
        r.data = tensor_data(t);
      }
      refs.push_back(r);
    }
    for (int32_t t : node.outputs) {
      const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
      refs.push_back(TensorRef{ti.dtype, ti.shape, tensor_data(t)});
    }
  }
}

namespace {

struct Prepared {
  std::vector<std::unique_ptr<Kernel>> kernels;
  MemoryPlan plan;
};

// The kernel set: the caller's choice, else $SYNET_ISA, else the best the CPU
// supports. Forcing a set the CPU lacks is an error, not a SIGILL later.
Expected<IsaLevel> session_isa(const std::string& requested) {
  const char* env = std::getenv("SYNET_ISA");
  IsaLevel isa = IsaLevel::kScalar;
  std::string error;
  if (resolve_isa(requested, env, cpu_features(), &isa, &error)) return isa;
  // A known name the CPU cannot run is a hardware limit; anything else a typo.
  const std::string_view name = !requested.empty() ? std::string_view(requested) : std::string_view(env ? env : "");
  IsaLevel parsed;
  return Status(isa_from_name(name, &parsed) ? StatusCode::kUnsupportedHardware : StatusCode::kInvalidArgument,
                error);
}

Expected<Prepared> prepare(const Model& model, int num_threads, IsaLevel isa) {
  const Graph& g = model.graph();
  Prepared p;
  KernelConfig config;
  config.num_threads = num_threads;
  config.isa = isa;
  config.cpu = &cpu_features();
  std::vector<size_t> scratch;
  std::vector<const TensorInfo*> ins;
  std::vector<TensorInfo*> outs;
  for (const Node& node : g.nodes) {
    const OpDef* def = find_op_def(node.op);
    if (def == nullptr) return Unsupported(cat("node '", node.name, "': no kernel for ", op_type_name(node.op)));
    ins.clear();
    outs.clear();
    for (int32_t t : node.inputs) ins.push_back(t < 0 ? nullptr : &g.tensors[static_cast<size_t>(t)]);
    // create() only reads output infos; the const_cast keeps one NodeView type.
    for (int32_t t : node.outputs) outs.push_back(const_cast<TensorInfo*>(&g.tensors[static_cast<size_t>(t)]));
    NodeView view{node, ins, outs};
    auto kernel = def->create(view, config);
    if (!kernel.ok()) return Status(kernel.status()).with_context(view.where());
    scratch.push_back((*kernel)->scratch_bytes());
    p.kernels.push_back(std::move(kernel).value());
  }
  p.plan = plan_memory(g, scratch);
  return p;
}

ArenaPlan summarize(const MemoryPlan& plan) {
  return ArenaPlan{plan.arena_bytes, plan.lower_bound_bytes, plan.max_scratch_bytes};
}

}  // namespace

Expected<ArenaPlan> Session::plan_arena(const Model& model, const SessionOptions& options) {
  if (options.num_threads < 1 || options.num_threads > 256)
    return InvalidArgument(cat("num_threads must be in [1, 256], got ", options.num_threads));
  SYNET_ASSIGN_OR_RETURN(IsaLevel isa, session_isa(options.isa));
  SYNET_ASSIGN_OR_RETURN(Prepared p, prepare(model, options.num_threads, isa));
  return summarize(p.plan);
}

Expected<std::unique_ptr<Session>> Session::create(std::shared_ptr<const Model> model, const SessionOptions& options) {
  if (!model) return InvalidArgument("Session::create: model is null");
  if (options.num_threads < 1 || options.num_threads > 256)
    return InvalidArgument(cat("num_threads must be in [1, 256], got ", options.num_threads));
  auto impl = std::make_unique<Impl>();
  impl->model = std::move(model);
  SYNET_ASSIGN_OR_RETURN(impl->isa, session_isa(options.isa));
  SYNET_ASSIGN_OR_RETURN(Prepared p, prepare(*impl->model, options.num_threads, impl->isa));
  impl->kernels = std::move(p.kernels);
  impl->plan = std::move(p.plan);
  impl->summary = summarize(impl->plan);

  const size_t need = impl->plan.arena_bytes;
  if (!options.arena.empty()) {
    if (reinterpret_cast<uintptr_t>(options.arena.data()) % kArenaAlignment != 0)
      return InvalidArgument("the caller-supplied arena must be 64-byte aligned");
    if (options.arena.size() < need)
      return Status(StatusCode::kArenaTooSmall,
                    cat("the arena needs ", need, " bytes but ", options.arena.size(), " were supplied"));
    impl->arena = options.arena.data();
  } else {
    impl->owned_arena = std::make_unique<AlignedBuffer>(need);
    impl->arena = impl->owned_arena->data();
  }
  impl->buffer_ptr.resize(impl->plan.buffer_offset.size());
  for (size_t b = 0; b < impl->buffer_ptr.size(); ++b) impl->buffer_ptr[b] = impl->arena + impl->plan.buffer_offset[b];
  const Graph& g = impl->graph();
  impl->scratch.assign(g.nodes.size(), nullptr);
  for (size_t n = 0; n < g.nodes.size(); ++n) {
    int32_t b = impl->plan.node_scratch_buffer[n];
    if (b >= 0) impl->scratch[n] = impl->buffer_ptr[static_cast<size_t>(b)];
  }
  impl->node_times_ns.assign(g.nodes.size(), 0);
  impl->pool = std::make_unique<ThreadPool>(options.num_threads);
  impl->rebuild_refs();
  return SessionFactory::make(std::move(impl));
}

Session::Session(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Session::~Session() = default;

Expected<int32_t> Session::Impl::find_io(std::string_view name, bool input) const {
  const Graph& g = graph();
  for (int32_t t : input ? g.inputs : g.outputs)
    if (g.tensors[static_cast<size_t>(t)].name == name) return t;
  std::string names;
  for (int32_t t : input ? g.inputs : g.outputs) names += cat(names.empty() ? "" : ", ", "'", g.tensors[static_cast<size_t>(t)].name, "'");
  return InvalidArgument(cat("the model has no ", input ? "input" : "output", " named '", name, "' (it has ", names, ")"));
}

Expected<TensorView> Session::input(std::string_view name) const {
  SYNET_ASSIGN_OR_RETURN(int32_t t, impl_->find_io(name, true));
  const TensorInfo& ti = impl_->graph().tensors[static_cast<size_t>(t)];
  return TensorView{ti.dtype, ti.shape, impl_->tensor_data(t)};
}

Expected<TensorView> Session::output(std::string_view name) const {
  SYNET_ASSIGN_OR_RETURN(int32_t t, impl_->find_io(name, false));
  const TensorInfo& ti = impl_->graph().tensors[static_cast<size_t>(t)];
  return TensorView{ti.dtype, ti.shape, impl_->tensor_data(t)};
}

namespace {
Status bind(Session::Impl& impl, int32_t t, void* data, size_t nbytes) {
  const TensorInfo& ti = impl.graph().tensors[static_cast<size_t>(t)];
  if (data == nullptr) return InvalidArgument(cat("binding '", ti.name, "': data is null"));
  if (nbytes != ti.nbytes())
    return InvalidArgument(cat("binding '", ti.name, "': ", nbytes, " bytes given, the tensor (", dtype_name(ti.dtype), " ",
                               ti.shape.to_string(), ") has ", ti.nbytes()));
  if (reinterpret_cast<uintptr_t>(data) % dtype_size(ti.dtype) != 0)
    return InvalidArgument(cat("binding '", ti.name, "': memory is not aligned to its element size"));
  impl.buffer_ptr[static_cast<size_t>(impl.plan.tensor_buffer[static_cast<size_t>(t)])] = static_cast<std::byte*>(data);
  impl.rebuild_refs();
  return {};
}
}  // namespace

Status Session::bind_input(std::string_view name, const void* data, size_t nbytes) {
  SYNET_ASSIGN_OR_RETURN(int32_t t, impl_->find_io(name, true));
  // Inputs are never written in place (the planner pins them), so the
  // const_cast cannot lead to a write into caller memory.
  return bind(*impl_, t, const_cast<void*>(data), nbytes);
}

Status Session::bind_output(std::string_view name, void* data, size_t nbytes) {
  SYNET_ASSIGN_OR_RETURN(int32_t t, impl_->find_io(name, false));
  const Graph& g = impl_->graph();
  const int32_t buf = impl_->plan.tensor_buffer[static_cast<size_t>(t)];
  for (int32_t in : g.inputs)
    if (impl_->plan.tensor_buffer[static_cast<size_t>(in)] == buf)
      return InvalidArgument(cat("output '", name, "' shares memory with an input; read it with output() instead"));
  return bind(*impl_, t, data, nbytes);
}

Status Session::run() {
  Impl& s = *impl_;
  const Graph& g = s.graph();
  const size_t n_nodes = g.nodes.size();
  for (size_t n = 0; n < n_nodes; ++n) {
    const Node& node = g.nodes[n];
    const TensorRef* base = s.refs.data() + s.ref_begin[n];
    KernelArgs args;
    args.inputs = std::span<const TensorRef>(base, node.inputs.size());
    args.outputs = std::span<const TensorRef>(base + node.inputs.size(), node.outputs.size());
    args.scratch = s.scratch[n];
    args.pool = s.pool.get();
    std::chrono::steady_clock::time_point t0;
    if (s.profiling) t0 = std::chrono::steady_clock::now();
    Status st = s.kernels[n]->run(args);
    if (s.profiling)
      s.node_times_ns[n] = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::steady_clock::now() - t0).count();
    if (!st.ok()) return std::move(st).with_context(cat("node '", node.name, "' (", op_type_name(node.op), "): "));
  }
  return {};
}

const Model& Session::model() const { return *impl_->model; }
const ArenaPlan& Session::arena_plan() const { return impl_->summary; }
int Session::num_threads() const { return impl_->pool->num_threads(); }
const char* Session::isa() const { return isa_name(impl_->isa); }
std::span<const int64_t> Session::node_times_ns() const { return impl_->node_times_ns; }
void Session::set_profiling(bool enabled) { impl_->profiling = enabled; }

}  // namespace synet
