#include "onnx_graph_builder.h"

#include <unordered_map>
#include <unordered_set>

#include "onnx_attrs.h"
#include "onnx_model.h"
#include "onnx_tensor.h"
#include "ops/op_def.h"
#include "str_cat.h"

namespace synet {

namespace {

using NameMap = std::unordered_map<std::string, int32_t>;

std::string node_name(const onnx::NodeProto& n, int index) {
  return n.name().empty() ? cat(n.op_type(), "_", index) : n.name();
}

// Maps an ONNX op onto a runtime op. Dropout is the identity at inference.
bool map_op(const onnx::NodeProto& n, OpType* op) {
  if (!is_default_onnx_domain(n.domain())) return false;
  if (n.op_type() == "Dropout") {
    *op = OpType::kIdentity;
    return true;
  }
  return op_type_from_onnx(n.op_type(), op) && find_op_def(*op) != nullptr;
}

// Every unsupported operator at once, so a user sees the whole list of work.
Status check_ops_supported(const onnx::GraphProto& g, int64_t opset) {
  std::vector<std::string> problems;
  for (int i = 0; i < g.node_size(); ++i) {
    const auto& n = g.node(i);
    std::string desc = onnx_node_desc(n, node_name(n, i), opset);
    OpType op;
    if (!is_default_onnx_domain(n.domain()))
      problems.push_back(cat(desc, ": domain '", n.domain(), "' is not supported"));
    else if (n.op_type() != "Constant" && !map_op(n, &op))
      problems.push_back(cat(desc, ": operator not supported"));
  }
  if (problems.empty()) return {};
  std::string msg = cat(problems.size(), " unsupported operator node(s): ");
  for (size_t i = 0; i < problems.size(); ++i) msg += (i ? "; " : "") + problems[i];
  return Unsupported(std::move(msg));
}

Status add_constant_node(const onnx::NodeProto& n, const std::string& desc, Graph* g, NameMap* names) {
  if (n.output_size() != 1 || n.output(0).empty())
    return InvalidModel(cat(desc, ": Constant must have exactly one output"));
  if (n.attribute_size() != 1)
    return InvalidModel(cat(desc, ": Constant must have exactly one value attribute, has ", n.attribute_size()));
  const auto& a = n.attribute(0);
  const std::string& out = n.output(0);
  if (names->count(out)) return InvalidModel(cat(desc, ": output '", out, "' is already defined elsewhere"));
  int32_t idx = -1;
  if (a.name() == "value" && a.type() == onnx::AttributeProto::TENSOR) {
    SYNET_ASSIGN_OR_RETURN(idx, add_tensor_proto(a.t(), out, cat(desc, ": attribute 'value'"), "", g));
  } else if (a.name() == "value_float" && a.type() == onnx::AttributeProto::FLOAT) {
    float v = a.f();
    idx = g->add_constant(out, DType::kFloat32, Shape{}, &v);
  } else if (a.name() == "value_int" && a.type() == onnx::AttributeProto::INT) {
    int64_t v = a.i();
    idx = g->add_constant(out, DType::kInt64, Shape{}, &v);
  } else if (a.name() == "value_floats" && a.type() == onnx::AttributeProto::FLOATS) {
    std::vector<float> v(a.floats().begin(), a.floats().end());
    idx = g->add_constant(out, DType::kFloat32, Shape{static_cast<int64_t>(v.size())}, v.data());
  } else if (a.name() == "value_ints" && a.type() == onnx::AttributeProto::INTS) {
    std::vector<int64_t> v(a.ints().begin(), a.ints().end());
    idx = g->add_constant(out, DType::kInt64, Shape{static_cast<int64_t>(v.size())}, v.data());
  } else {
    return Unsupported(cat(desc, ": Constant attribute '", a.name(), "' is not supported"));
  }
  (*names)[out] = idx;
  return {};
}

std::string file_dims(const onnx::TensorShapeProto& s) {
  std::string r;
  for (int i = 0; i < s.dim_size(); ++i) {
    if (i) r += 'x';
    const auto& d = s.dim(i);
    r += d.has_dim_value() ? std::to_string(d.dim_value()) : (d.has_dim_param() ? d.dim_param() : "?");
  }
  return r.empty() ? "scalar" : r;
}

// Beyond this an input could not be allocated anyway, and op shape
// arithmetic stays far from int64 overflow.
constexpr int64_t kMaxInputElements = int64_t{1} << 36;

Status check_input_size(const std::string& name, const Shape& s) {
  int64_t n = 1;
  for (int i = 0; i < s.rank; ++i) {
    // Valid ONNX, but a robot's inputs are never empty and the kernels do not
    // promise to handle zero-size operands: refuse it as unsupported.
    if (s[i] == 0)
      return Unsupported(cat("input '", name, "': shape ", s.to_string(),
                             " has a zero-size dimension; SyNeT-RT runs non-empty inputs only"));
    if (s[i] < 0 || s[i] > kMaxInputElements / n)
      return InvalidArgument(cat("input '", name, "': shape ", s.to_string(), " is empty or too large"));
    n *= s[i];
  }
  return {};
}

Expected<Shape> input_shape_unchecked(const onnx::ValueInfoProto& vi, const ImportOptions& options) {
  const std::string& name = vi.name();
  const auto& tt = vi.type().tensor_type();
  const std::string hint = cat("; pass its shape, e.g. --input ", name, ":1x3x240x320");
  for (const auto& [n, s] : options.input_shapes) {
    if (n != name) continue;
    if (tt.has_shape() && tt.shape().dim_size() != s.rank)
      return InvalidArgument(cat("input '", name, "': given shape ", s.to_string(), " has rank ", s.rank,
                                 " but the model's input is ", file_dims(tt.shape()), " (rank ", tt.shape().dim_size(), ")"));
    return s;
  }
  if (!tt.has_shape()) return InvalidArgument(cat("input '", name, "' has no shape in the model", hint));
  if (tt.shape().dim_size() > kMaxRank)
    return Unsupported(cat("input '", name, "': rank ", tt.shape().dim_size(), " exceeds ", kMaxRank));
  Shape s;
  for (int i = 0; i < tt.shape().dim_size(); ++i) {
    const auto& d = tt.shape().dim(i);
    if (!d.has_dim_value() || d.dim_value() <= 0)
      return InvalidArgument(cat("input '", name, "' has ", d.has_dim_param() ? "symbolic" : "unknown", " dim ", i,
                                 " (model says ", file_dims(tt.shape()), ")", hint));
    s[s.rank++] = d.dim_value();
  }
  return s;
}

Expected<Shape> input_shape(const onnx::ValueInfoProto& vi, const ImportOptions& options) {
  SYNET_ASSIGN_OR_RETURN(Shape s, input_shape_unchecked(vi, options));
  SYNET_RETURN_IF_ERROR(check_input_size(vi.name(), s));
  return s;
}

}  // namespace

Expected<BuiltGraph> build_graph(const onnx::ModelProto& model, int64_t opset, const ImportOptions& options,
                                 const std::string& base_dir) {
  const onnx::GraphProto& og = model.graph();
  SYNET_RETURN_IF_ERROR(check_ops_supported(og, opset));
  BuiltGraph built;
  Graph& g = built.graph;
  NameMap names;

  for (const auto& init : og.initializer()) {
    if (init.name().empty()) return InvalidModel("an initializer has no name");
    if (names.count(init.name())) return InvalidModel(cat("initializer '", init.name(), "' is defined twice"));
    SYNET_ASSIGN_OR_RETURN(int32_t idx,
                           add_tensor_proto(init, init.name(), cat("initializer '", init.name(), "'"), base_dir, &g));
    names[init.name()] = idx;
  }
  if (og.sparse_initializer_size() > 0) return Unsupported("sparse initializers are not supported");

  std::unordered_set<std::string> real_inputs;
  for (const auto& vi : og.input()) {
    if (names.count(vi.name())) {
      // Initializer listed as input (IR < 4 style): a constant, unless it is one we already took as input.
      if (real_inputs.count(vi.name())) return InvalidModel(cat("graph input '", vi.name(), "' is listed twice"));
      continue;
    }
    if (vi.name().empty()) return InvalidModel("a graph input has no name");
    if (!vi.type().has_tensor_type())
      return Unsupported(cat("input '", vi.name(), "' is not a tensor (sequence/map inputs are not supported)"));
    SYNET_ASSIGN_OR_RETURN(DType dt, dtype_from_onnx(vi.type().tensor_type().elem_type(), cat("input '", vi.name(), "'")));
    SYNET_ASSIGN_OR_RETURN(Shape shape, input_shape(vi, options));
    int32_t idx = g.add_tensor(vi.name(), dt, shape, TensorKind::kInput);
    names[vi.name()] = idx;
    real_inputs.insert(vi.name());
    g.inputs.push_back(idx);
  }
  for (const auto& [n, s] : options.input_shapes) {
    if (real_inputs.count(n)) continue;
    std::string list;
    for (const auto& vi : og.input())
      if (real_inputs.count(vi.name())) list += cat(list.empty() ? "" : ", ", "'", vi.name(), "'");
    return InvalidArgument(cat("--input '", n, "': the model has no input of that name (its inputs: ",
                               list.empty() ? "none" : list, ")"));
  }

  // Outputs first, so nodes may appear out of topological order; the shape
  // pass sorts them.
  std::vector<const onnx::NodeProto*> protos;
  for (int i = 0; i < og.node_size(); ++i) {
    const auto& n = og.node(i);
    std::string name = node_name(n, i);
    std::string desc = onnx_node_desc(n, name, opset);
    if (n.op_type() == "Constant") {
      SYNET_RETURN_IF_ERROR(add_constant_node(n, desc, &g, &names));
      continue;
    }
    Node node;
    node.name = name;
    if (!map_op(n, &node.op)) return Internal(cat(desc, ": op mapping changed"));
    SYNET_RETURN_IF_ERROR(convert_attributes(n, opset, &node));
    int num_outputs = n.output_size();
    if (n.op_type() == "Dropout") num_outputs = std::min(num_outputs, 1);  // mask checked below
    while (num_outputs > 0 && n.output(num_outputs - 1).empty()) --num_outputs;
    for (int k = 0; k < num_outputs; ++k) {
      std::string out = n.output(k);
      if (out.empty()) out = cat(name, ":unused_output_", k);
      if (names.count(out))
        return InvalidModel(cat(desc, ": output '", out, "' is already produced by another node, initializer or input"));
      int32_t idx = g.add_tensor(out, DType::kUndefined, Shape{}, TensorKind::kIntermediate);
      names[out] = idx;
      node.outputs.push_back(idx);
    }
    g.nodes.push_back(std::move(node));
    protos.push_back(&n);
  }

  std::unordered_set<std::string> used;
  for (const auto& n : og.node())
    for (const auto& in : n.input()) used.insert(in);
  for (const auto& o : og.output()) used.insert(o.name());

  for (size_t i = 0; i < g.nodes.size(); ++i) {
    const onnx::NodeProto& n = *protos[i];
    Node& node = g.nodes[i];
    std::string desc = onnx_node_desc(n, node.name, opset);
    int num_inputs = n.input_size();
    if (n.op_type() == "Dropout") {
      if (n.output_size() > 1 && !n.output(1).empty() && used.count(n.output(1)))
        return Unsupported(cat(desc, ": the mask output '", n.output(1), "' is used; only inference-mode Dropout"
                               " (no mask) is supported"));
      if (n.input_size() > 2 && !n.input(2).empty()) {
        auto it = names.find(n.input(2));
        bool is_false_const = it != names.end() && g.tensors[static_cast<size_t>(it->second)].is_constant() &&
                              g.tensors[static_cast<size_t>(it->second)].nbytes() == 1 &&
                              *g.tensors[static_cast<size_t>(it->second)].as<uint8_t>() == 0;
        if (!is_false_const)
          return Unsupported(cat(desc, ": training_mode must be a constant false; export the model in eval() mode"));
      }
      num_inputs = std::min(num_inputs, 1);
      if (node.outputs.empty()) return InvalidModel(cat(desc, ": Dropout has no output"));
    }
    while (num_inputs > 0 && n.input(num_inputs - 1).empty()) --num_inputs;
    for (int k = 0; k < num_inputs; ++k) {
      const std::string& in = n.input(k);
      if (in.empty()) {
        node.inputs.push_back(-1);
        continue;
      }
      auto it = names.find(in);
      if (it == names.end())
        return InvalidModel(cat(desc, ": input '", in, "' is not produced by any node, initializer or graph input"));
      node.inputs.push_back(it->second);
    }
  }

  for (const auto& vi : og.output()) {
    auto it = names.find(vi.name());
    if (it == names.end())
      return InvalidModel(cat("graph output '", vi.name(), "' is not produced by any node, initializer or input"));
    for (int32_t o : g.outputs)
      if (o == it->second) return InvalidModel(cat("graph output '", vi.name(), "' is listed twice"));
    g.outputs.push_back(it->second);
    std::optional<Shape> declared;
    const auto& tt = vi.type().tensor_type();
    if (tt.has_shape() && tt.shape().dim_size() <= kMaxRank) {
      Shape s;
      bool concrete = true;
      for (const auto& d : tt.shape().dim()) {
        concrete = concrete && d.has_dim_value() && d.dim_value() >= 0;
        s[s.rank++] = d.dim_value();
      }
      if (concrete) declared = s;
    }
    built.declared_output_shapes.push_back(declared);
  }
  if (g.outputs.empty()) return InvalidModel("the model has no graph outputs");
  return built;
}

}  // namespace synet
