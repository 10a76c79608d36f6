// Model loading: mmap (or borrow) a deploy file, parse and structurally check
// it (deploy_reader), then verify op semantics before anyone can run it.
#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "deploy/deploy_reader.h"
#include "model_impl.h"
#include "ops/op_def.h"
#include "str_cat.h"

namespace synet {

Status verify_graph_semantics(const Graph& graph) {
  const auto ntensors = static_cast<int32_t>(graph.tensors.size());
  std::vector<const TensorInfo*> ins;
  std::vector<TensorInfo> outs;
  std::vector<TensorInfo*> out_ptrs;
  for (size_t n = 0; n < graph.nodes.size(); ++n) {
    const Node& node = graph.nodes[n];
    const OpDef* def = find_op_def(node.op);
    if (def == nullptr) {
      return Unsupported(cat("node ", n, " '", node.name, "': operator ", op_type_name(node.op),
                             " has no implementation in this runtime build"));
    }
    ins.clear();
    for (int32_t t : node.inputs) {
      if (t < -1 || t >= ntensors) return InvalidModel(cat("node ", n, " '", node.name, "': input tensor index ", t, " out of range"));
      ins.push_back(t < 0 ? nullptr : &graph.tensors[static_cast<size_t>(t)]);
    }
    outs.assign(node.outputs.size(), TensorInfo{});
    out_ptrs.clear();
    for (size_t o = 0; o < node.outputs.size(); ++o) {
      int32_t t = node.outputs[o];
      if (t < 0 || t >= ntensors) return InvalidModel(cat("node ", n, " '", node.name, "': output tensor index ", t, " out of range"));
      outs[o].name = graph.tensors[static_cast<size_t>(t)].name;
      out_ptrs.push_back(&outs[o]);
    }
    NodeView view{node, ins, out_ptrs};
    SYNET_RETURN_IF_ERROR(def->infer(view).with_context(view.where()));
    for (size_t o = 0; o < node.outputs.size(); ++o) {
      const TensorInfo& stored = graph.tensors[static_cast<size_t>(node.outputs[o])];
      if (stored.dtype != outs[o].dtype || stored.shape != outs[o].shape) {
        return InvalidModel(cat(view.where(), "output ", o, " '", stored.name, "' is recorded as ",
                                dtype_name(stored.dtype), " ", stored.shape.to_string(),
                                " but the op computes ", dtype_name(outs[o].dtype), " ",
                                outs[o].shape.to_string()));
      }
    }
  }
  for (const auto* list : {&graph.inputs, &graph.outputs}) {
    for (int32_t t : *list)
      if (t < 0 || t >= ntensors) return InvalidModel(cat("graph input/output tensor index ", t, " out of range"));
  }
  for (int32_t t : graph.inputs) {
    const TensorInfo& ti = graph.tensors[static_cast<size_t>(t)];
    if (dtype_size(ti.dtype) == 0) return InvalidModel(cat("graph input '", ti.name, "' has no dtype"));
  }
  if (graph.outputs.empty()) return InvalidModel("the graph has no outputs");
  return {};
}

namespace {

Expected<std::shared_ptr<const Model>> finish(std::unique_ptr<Model::Impl> impl);

}  // namespace

Model::Model(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Model::~Model() {
  if (impl_ && impl_->mapping != nullptr) munmap(impl_->mapping, impl_->mapping_bytes);
}

const std::vector<TensorDesc>& Model::inputs() const { return impl_->inputs; }
const std::vector<TensorDesc>& Model::outputs() const { return impl_->outputs; }
size_t Model::weight_bytes() const { return impl_->weight_bytes; }
std::string_view Model::metadata(std::string_view key) const { return impl_->graph.metadata_value(key); }
const Graph& Model::graph() const { return impl_->graph; }

// Friend-free construction: Model's constructor is private, so build through
// a local subclass-free helper that has access via this translation unit.
struct ModelFactory {
  static std::shared_ptr<const Model> make(std::unique_ptr<Model::Impl> impl) {
    return std::shared_ptr<const Model>(new Model(std::move(impl)));
  }
};

namespace {

Expected<std::shared_ptr<const Model>> finish(std::unique_ptr<Model::Impl> impl) {
  const Graph& g = impl->graph;
  if (Status s = verify_graph_semantics(g); !s.ok()) {
    if (impl->mapping != nullptr) munmap(impl->mapping, impl->mapping_bytes);
    impl->mapping = nullptr;
    return s;
  }
  for (int32_t t : g.inputs) {
    const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
    impl->inputs.push_back({ti.name, ti.dtype, ti.shape});
  }
  for (int32_t t : g.outputs) {
    const TensorInfo& ti = g.tensors[static_cast<size_t>(t)];
    impl->outputs.push_back({ti.name, ti.dtype, ti.shape});
  }
  for (const TensorInfo& ti : g.tensors)
    if (ti.is_constant()) impl->weight_bytes += ti.nbytes();
  return ModelFactory::make(std::move(impl));
}

}  // namespace

Expected<std::shared_ptr<const Model>> Model::load(const std::string& path, const LoadOptions& options) {
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return IoError(cat("cannot open '", path, "': ", std::strerror(errno)));
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    int err = errno;
    ::close(fd);
    return IoError(cat("cannot stat '", path, "': ", std::strerror(err)));
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    return IoError(cat("'", path, "' is not a regular file"));
  }
  const auto size = static_cast<size_t>(st.st_size);
  if (size == 0) {
    ::close(fd);
    return InvalidModel(cat("'", path, "' is empty, not a .synet deploy file"));
  }
  void* map = ::mmap(nullptr, size, PROT_READ, MAP_PRIVATE, fd, 0);
  int map_err = errno;
  ::close(fd);
  if (map == MAP_FAILED) return IoError(cat("cannot map '", path, "': ", std::strerror(map_err)));

  auto impl = std::make_unique<Impl>();
  impl->mapping = map;
  impl->mapping_bytes = size;
  ParseOptions popt;
  popt.verify_checksum = options.verify_checksum;
  auto graph = parse_deploy_file(std::span<const std::byte>(static_cast<const std::byte*>(map), size), popt);
  if (!graph.ok()) {
    munmap(map, size);
    impl->mapping = nullptr;
    return Status(graph.status()).with_context(cat("'", path, "': "));
  }
  impl->graph = std::move(graph).value();
  auto model = finish(std::move(impl));
  if (!model.ok()) return Status(model.status()).with_context(cat("'", path, "': "));
  return model;
}

Expected<std::shared_ptr<const Model>> Model::from_buffer(std::span<const std::byte> bytes, const LoadOptions& options) {
  if (reinterpret_cast<uintptr_t>(bytes.data()) % 64 != 0)
    return InvalidArgument("deploy buffer must start on a 64-byte boundary (its weights are used in place)");
  ParseOptions popt;
  popt.verify_checksum = options.verify_checksum;
  auto graph = parse_deploy_file(bytes, popt);
  if (!graph.ok()) return graph.status();
  auto impl = std::make_unique<Impl>();
  impl->graph = std::move(graph).value();
  return finish(std::move(impl));
}

Expected<std::shared_ptr<const Model>> Model::from_graph(Graph graph) {
  SYNET_RETURN_IF_ERROR(validate_graph_structure(graph));
  auto impl = std::make_unique<Impl>();
  impl->graph = std::move(graph);
  return finish(std::move(impl));
}

}  // namespace synet
