// Builds small ONNX ModelProtos in C++ for the importer tests.
#pragma once

#include <cstddef>
#include <cstring>
#include <initializer_list>
#include <map>
#include <memory>
#include <random>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include <onnx/onnx_pb.h>

#include "deploy/deploy_writer.h"
#include "onnx_import.h"
#include "passes.h"
#include "ops/op_def.h"
#include "synet/synet.h"

namespace synet::testing {

class OnnxBuilder {
 public:
  explicit OnnxBuilder(int64_t opset = 13) {
    model_.set_ir_version(7);
    model_.set_producer_name("synet-test");
    auto* op = model_.add_opset_import();
    op->set_domain("");
    op->set_version(opset);
  }

  onnx::GraphProto* graph() { return model_.mutable_graph(); }
  onnx::ModelProto& model() { return model_; }

  // dims < 0 become a symbolic dim named "N".
  void input(const std::string& name, std::vector<int64_t> dims, int32_t elem = onnx::TensorProto::FLOAT) {
    value_info(graph()->add_input(), name, dims, elem);
  }
  void output(const std::string& name, std::vector<int64_t> dims = {}, int32_t elem = onnx::TensorProto::FLOAT,
              bool with_shape = false) {
    auto* vi = graph()->add_output();
    vi->set_name(name);
    vi->mutable_type()->mutable_tensor_type()->set_elem_type(elem);
    if (with_shape) set_dims(vi, dims);
  }

  onnx::TensorProto* init_f32(const std::string& name, std::vector<int64_t> dims, std::vector<float> v,
                              bool raw = true) {
    auto* t = graph()->add_initializer();
    fill(t, name, dims, onnx::TensorProto::FLOAT);
    if (raw) {
      t->set_raw_data(std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float)));
    } else {
      for (float f : v) t->add_float_data(f);
    }
    return t;
  }
  onnx::TensorProto* init_i64(const std::string& name, std::vector<int64_t> dims, std::vector<int64_t> v,
                              bool raw = false) {
    auto* t = graph()->add_initializer();
    fill(t, name, dims, onnx::TensorProto::INT64);
    if (raw) {
      t->set_raw_data(std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(int64_t)));
    } else {
      for (int64_t i : v) t->add_int64_data(i);
    }
    return t;
  }
  void scalar_f32(const std::string& name, float v) { init_f32(name, {}, {v}); }

  onnx::NodeProto* node(const std::string& op, std::vector<std::string> ins, std::vector<std::string> outs,
                        const std::string& name = "") {
    auto* n = graph()->add_node();
    n->set_op_type(op);
    n->set_name(name.empty() ? op + "_" + std::to_string(graph()->node_size()) : name);
    for (auto& i : ins) n->add_input(i);
    for (auto& o : outs) n->add_output(o);
    return n;
  }

  static void attr_i(onnx::NodeProto* n, const std::string& name, int64_t v) {
    auto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INT);
    a->set_i(v);
  }
  static void attr_f(onnx::NodeProto* n, const std::string& name, float v) {
    auto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::FLOAT);
    a->set_f(v);
  }
  static void attr_ints(onnx::NodeProto* n, const std::string& name, std::vector<int64_t> v) {
    auto* a = n->add_attribute();
    a->set_name(name);
    a->set_type(onnx::AttributeProto::INTS);
    for (int64_t i : v) a->add_ints(i);
  }

  std::string bytes() const { return model_.SerializeAsString(); }

  Expected<Graph> import(const ImportOptions& opt = {}) const {
    std::string b = bytes();
    return import_onnx_bytes(std::span<const std::byte>(reinterpret_cast<const std::byte*>(b.data()), b.size()),
                             opt);
  }

 private:
  static void fill(onnx::TensorProto* t, const std::string& name, const std::vector<int64_t>& dims, int32_t type) {
    t->set_name(name);
    t->set_data_type(type);
    for (int64_t d : dims) t->add_dims(d);
  }
  static void set_dims(onnx::ValueInfoProto* vi, const std::vector<int64_t>& dims) {
    auto* shape = vi->mutable_type()->mutable_tensor_type()->mutable_shape();
    for (int64_t d : dims) {
      auto* dim = shape->add_dim();
      if (d < 0) {
        dim->set_dim_param("N");
      } else {
        dim->set_dim_value(d);
      }
    }
  }
  static void value_info(onnx::ValueInfoProto* vi, const std::string& name, const std::vector<int64_t>& dims,
                         int32_t elem) {
    vi->set_name(name);
    vi->mutable_type()->mutable_tensor_type()->set_elem_type(elem);
    set_dims(vi, dims);
  }

  onnx::ModelProto model_;
};

inline std::vector<float> randf(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> d(-1.f, 1.f);
  std::vector<float> v(n);
  for (float& f : v) f = d(rng);
  return v;
}

// The graph's node types in order, and its first node of type `op` (null if none).
inline std::vector<OpType> node_ops(const Graph& g) {
  std::vector<OpType> r;
  for (const Node& n : g.nodes) r.push_back(n.op);
  return r;
}
inline const Node* find_node(const Graph& g, OpType op) {
  for (const Node& n : g.nodes)
    if (n.op == op) return &n;
  return nullptr;
}

// Binds every graph input to data (by name) and folds the graph with the
// reference kernels (the importer's constant folder as interpreter); returns
// every graph output, in order (empty after a failed expectation).
inline std::vector<std::vector<float>> fold_with_inputs(Graph g,
                                                        const std::map<std::string, std::vector<float>>& inputs) {
  for (int32_t ti : g.inputs) {
    TensorInfo& t = g.tensors[static_cast<size_t>(ti)];
    const auto& data = inputs.at(t.name);
    EXPECT_EQ(t.nbytes(), data.size() * sizeof(float)) << t.name;
    auto buf = std::make_shared<AlignedBuffer>(t.nbytes());
    std::memcpy(buf->data(), data.data(), t.nbytes());
    t.kind = TensorKind::kConstant;
    t.data = buf->data();
    g.storage.push_back(buf);
  }
  g.inputs.clear();
  const Status s = resolve_shapes_and_fold(g);
  EXPECT_TRUE(s.ok()) << s.to_string();
  EXPECT_TRUE(g.nodes.empty());
  std::vector<std::vector<float>> outs;
  for (int32_t o : g.outputs) {
    const TensorInfo& out = g.tensors[static_cast<size_t>(o)];
    if (!out.is_constant()) return {};
    outs.emplace_back(out.as<float>(), out.as<float>() + out.shape.numel());
  }
  return outs;
}

// `g` through a deploy file and a Session (so kernels get their scratch from
// the planned arena), on 2 threads with kernel set `isa` ("" = the best
// here): output `out` for inputs by name; empty after a failed expectation.
inline std::vector<float> run_deployed(const Graph& g, const std::map<std::string, std::vector<float>>& in,
                                       const char* isa, const std::string& out) {
  auto bytes = serialize_deploy_file(g);
  EXPECT_TRUE(bytes.ok()) << bytes.status().to_string();
  if (!bytes.ok()) return {};
  AlignedBuffer file(bytes->size());
  std::memcpy(file.data(), bytes->data(), bytes->size());
  auto model = Model::from_buffer(std::span<const std::byte>(file.data(), file.size()));
  EXPECT_TRUE(model.ok()) << model.status().to_string();
  if (!model.ok()) return {};
  SessionOptions opt;
  opt.num_threads = 2;
  opt.isa = isa;
  auto session = Session::create(*model, opt);
  EXPECT_TRUE(session.ok()) << session.status().to_string();
  if (!session.ok()) return {};
  for (const auto& [name, data] : in) {
    auto view = (*session)->input(name);
    EXPECT_TRUE(view.ok()) << name;
    if (!view.ok()) return {};
    std::memcpy(view->ptr, data.data(), data.size() * sizeof(float));
  }
  EXPECT_TRUE((*session)->run().ok());
  auto y = (*session)->output(out);
  EXPECT_TRUE(y.ok()) << out;
  if (!y.ok()) return {};
  return std::vector<float>(y->data<float>(), y->data<float>() + y->numel());
}

inline bool ops_available(std::initializer_list<OpType> ops) {
  for (OpType op : ops)
    if (find_op_def(op) == nullptr) return false;
  return true;
}

}  // namespace synet::testing
