#include "node_case.h"

#include <onnx/onnx_pb.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <span>
#include <sstream>
#include <vector>

#include "graph.h"
#include "onnx_import.h"
#include "onnx_tensor.h"
#include "synet/synet.h"

namespace synet {
namespace {

namespace fs = std::filesystem;

CaseOutcome outcome(CaseResult r, std::string msg) { return {r, std::move(msg)}; }

// A failure of ours unless the runtime/importer says "we do not do this".
CaseOutcome from_status(const Status& st, const char* stage) {
  return outcome(st.code() == StatusCode::kUnsupported ? CaseResult::kUnsupported : CaseResult::kFail,
                 std::string(stage) + ": " + st.to_string());
}

template <class Proto>
bool read_proto(const fs::path& path, Proto* out) {
  std::ifstream f(path, std::ios::binary);
  return f && out->ParseFromIstream(&f);
}

struct DecodedTensor {
  std::string name;  // as stored in the .pb (the graph input/output name)
  const TensorInfo* info = nullptr;
};

// Decodes every `prefix`_N.pb in `dir` into `scratch` (which owns the bytes). The
// returned pointers are valid until `scratch` is next added to.
Expected<std::vector<DecodedTensor>> read_tensors(const fs::path& dir, const char* prefix, Graph* scratch) {
  std::vector<int32_t> ids;
  std::vector<std::string> names;
  for (int j = 0;; ++j) {
    const fs::path p = dir / (std::string(prefix) + "_" + std::to_string(j) + ".pb");
    if (!fs::exists(p)) break;
    onnx::TensorProto t;
    if (!read_proto(p, &t)) return InvalidModel("cannot parse " + p.string() + " as a TensorProto");
    SYNET_ASSIGN_OR_RETURN(int32_t id, add_tensor_proto(t, prefix + std::to_string(j), p.filename().string(),
                                                       dir.string(), scratch));
    ids.push_back(id);
    names.push_back(t.name());
  }
  // Pointers only after all adds: the tensor vector may have grown meanwhile.
  std::vector<DecodedTensor> out;
  for (size_t k = 0; k < ids.size(); ++k) out.push_back({names[k], &scratch->tensors[static_cast<size_t>(ids[k])]});
  return out;
}

// ONNX lets shape parameters (Reshape's shape, Slice's starts, Resize's
// scales, ...) and quantization parameters be graph inputs; a deployed SyNeT-RT model has them folded into
// constants at convert time, as `synet convert` requires. For single-node tests
// with one data set, such inputs are turned into initializers holding the test
// data, so the op itself is still tested. Returns how many were frozen.
int freeze_shape_parameters(onnx::ModelProto* proto, const fs::path& set_dir) {
  struct ParamInputs {
    const char* op;
    std::vector<int> inputs;
  };
  static const ParamInputs kParams[] = {
      {"Reshape", {1}},     {"Slice", {1, 2, 3, 4}}, {"Unsqueeze", {1}},  {"Squeeze", {1}},
      {"ReduceSum", {1}},   {"ReduceMean", {1}},     {"ReduceMax", {1}},  {"ReduceL2", {1}},
      {"Pad", {1, 2, 3}},   {"Expand", {1}},         {"Split", {1}},      {"Resize", {1, 2, 3}},
      {"ConstantOfShape", {0}}, {"Range", {0, 1, 2}},
      // Quantization parameters are constants of a calibrated model.
      {"QuantizeLinear", {1, 2}}, {"DequantizeLinear", {1, 2}},
  };
  onnx::GraphProto* g = proto->mutable_graph();
  if (g->node_size() != 1) return 0;
  const onnx::NodeProto& node = g->node(0);
  const ParamInputs* params = nullptr;
  for (const auto& p : kParams)
    if (node.op_type() == p.op) params = &p;
  if (params == nullptr) return 0;
  int frozen = 0;
  for (int gi = g->input_size() - 1; gi >= 0; --gi) {
    const std::string name = g->input(gi).name();
    bool is_param = false;
    for (int k : params->inputs)
      if (k < node.input_size() && node.input(k) == name) is_param = true;
    if (!is_param) continue;
    onnx::TensorProto t;
    if (!read_proto(set_dir / ("input_" + std::to_string(gi) + ".pb"), &t)) continue;
    t.set_name(name);
    *g->add_initializer() = t;
    g->mutable_input()->DeleteSubrange(gi, 1);
    ++frozen;
  }
  return frozen;
}

std::string compare_output(const std::string& name, const TensorView& got, const TensorInfo& want,
                           const CaseOptions& opt) {
  std::ostringstream os;
  if (got.dtype != want.dtype) {
    os << "output '" << name << "': dtype " << dtype_name(got.dtype) << ", expected " << dtype_name(want.dtype);
    return os.str();
  }
  if (got.shape != want.shape) {
    os << "output '" << name << "': shape " << got.shape.to_string() << ", expected " << want.shape.to_string();
    return os.str();
  }
  const int64_t n = want.shape.numel();
  int64_t bad = 0, first = -1;
  double worst = 0;
  if (want.dtype == DType::kFloat32) {
    const float* g = got.data<float>();
    const float* w = want.as<float>();
    for (int64_t i = 0; i < n; ++i) {
      const double a = g[i], b = w[i];
      bool ok;
      if (std::isnan(b) || std::isnan(a)) {
        ok = std::isnan(a) && std::isnan(b);
      } else if (std::isinf(b) || std::isinf(a)) {
        ok = a == b;
      } else {
        const double e = std::fabs(a - b);
        ok = e <= opt.atol + opt.rtol * std::fabs(b);
        worst = std::max(worst, e);
      }
      if (!ok && bad++ == 0) first = i;
    }
    if (bad) {
      os << "output '" << name << "': " << bad << " of " << n << " values off (max abs err " << worst
         << "); first at " << first << ": got " << g[first] << ", expected " << w[first];
    }
  } else {
    const size_t item = dtype_size(want.dtype);
    const auto* g = static_cast<const unsigned char*>(got.ptr);
    const auto* w = reinterpret_cast<const unsigned char*>(want.data);
    for (int64_t i = 0; i < n; ++i)
      if (std::memcmp(g + i * item, w + i * item, item) != 0 && bad++ == 0) first = i;
    if (bad) {
      os << "output '" << name << "': " << bad << " of " << n << " " << dtype_name(want.dtype)
         << " values differ; first at index " << first;
      if (want.dtype == DType::kInt64)
        os << ": got " << got.data<int64_t>()[first] << ", expected " << want.as<int64_t>()[first];
      else if (want.dtype == DType::kInt32)
        os << ": got " << got.data<int32_t>()[first] << ", expected " << want.as<int32_t>()[first];
      else
        os << ": got " << int(g[first]) << ", expected " << int(w[first]);
    }
  }
  return os.str();
}

}  // namespace

const char* case_result_name(CaseResult r) {
  switch (r) {
    case CaseResult::kPass: return "pass";
    case CaseResult::kFail: return "fail";
    case CaseResult::kUnsupported: return "unsupported";
    case CaseResult::kCrash: return "crash";
    case CaseResult::kTimeout: return "timeout";
  }
  return "?";
}

std::string node_case_op_type(const std::string& case_dir, int* node_count) {
  onnx::ModelProto m;
  *node_count = 0;
  if (!read_proto(fs::path(case_dir) / "model.onnx", &m) || m.graph().node_size() == 0) return "";
  *node_count = m.graph().node_size();
  return m.graph().node(0).op_type();
}

CaseOutcome run_node_case(const std::string& case_dir, const CaseOptions& options) {
  const fs::path dir(case_dir);
  onnx::ModelProto proto;
  if (!read_proto(dir / "model.onnx", &proto)) return outcome(CaseResult::kFail, "cannot parse model.onnx");
  for (const auto& vi : proto.graph().input())
    if (!vi.type().has_tensor_type())
      return outcome(CaseResult::kUnsupported, "graph input '" + vi.name() + "' is not a tensor");
  for (const auto& vi : proto.graph().output())
    if (!vi.type().has_tensor_type())
      return outcome(CaseResult::kUnsupported, "graph output '" + vi.name() + "' is not a tensor");

  std::vector<fs::path> sets;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_directory() && e.path().filename().string().rfind("test_data_set_", 0) == 0) sets.push_back(e.path());
  std::sort(sets.begin(), sets.end());
  if (sets.empty()) return outcome(CaseResult::kFail, "no test_data_set_* directory");

  // Shapes come from the data so that models with symbolic dims import too.
  Graph first_inputs;
  auto in0 = read_tensors(sets[0], "input", &first_inputs);
  if (!in0.ok()) return from_status(in0.status(), "reading inputs");
  ImportOptions iopt;
  const onnx::ModelProto original = proto;  // input order of the data files
  if (sets.size() == 1) freeze_shape_parameters(&proto, sets[0]);
  for (size_t j = 0; j < in0->size() && j < static_cast<size_t>(original.graph().input_size()); ++j) {
    const std::string& name = original.graph().input(static_cast<int>(j)).name();
    const bool still_input = std::any_of(proto.graph().input().begin(), proto.graph().input().end(),
                                         [&](const onnx::ValueInfoProto& vi) { return vi.name() == name; });
    if (still_input) iopt.input_shapes.emplace_back(name, (*in0)[j].info->shape);
  }

  std::string bytes;
  if (!proto.SerializeToString(&bytes)) return outcome(CaseResult::kFail, "cannot re-serialize model.onnx");
  auto graph = import_onnx_bytes(std::span<const std::byte>(reinterpret_cast<const std::byte*>(bytes.data()), bytes.size()), iopt);
  if (!graph.ok()) return from_status(graph.status(), "import");
  auto model = Model::from_graph(std::move(*graph));
  if (!model.ok()) return from_status(model.status(), "Model::from_graph");
  SessionOptions sopt;
  sopt.num_threads = options.num_threads;
  auto session = Session::create(*model, sopt);
  if (!session.ok()) return from_status(session.status(), "Session::create");

  for (const fs::path& set : sets) {
    // One graph each: adding to a graph moves its tensors, and the pointers must stay valid.
    Graph in_store, out_store;
    auto inputs = read_tensors(set, "input", &in_store);
    if (!inputs.ok()) return from_status(inputs.status(), "reading inputs");
    auto outputs = read_tensors(set, "output", &out_store);
    if (!outputs.ok()) return from_status(outputs.status(), "reading expected outputs");
    const std::string where = set.filename().string() + ": ";

    for (size_t j = 0; j < inputs->size(); ++j) {
      const DecodedTensor& in = (*inputs)[j];
      std::string name = j < static_cast<size_t>(original.graph().input_size())
                             ? original.graph().input(static_cast<int>(j)).name()
                             : in.name;
      const auto& model_inputs = (*model)->inputs();
      // The importer may drop an input no output depends on; nothing to bind then.
      if (std::none_of(model_inputs.begin(), model_inputs.end(), [&](const TensorDesc& d) { return d.name == name; }))
        continue;
      auto view = (*session)->input(name);
      if (!view.ok()) return from_status(view.status(), (where + "input").c_str());
      if (view->dtype != in.info->dtype || view->shape != in.info->shape)
        return outcome(CaseResult::kFail, where + "input '" + name + "' is " + dtype_name(view->dtype) + " " +
                                              view->shape.to_string() + " in the model but " +
                                              dtype_name(in.info->dtype) + " " + in.info->shape.to_string() +
                                              " in the data");
      if (view->nbytes()) std::memcpy(view->ptr, in.info->data, view->nbytes());
    }
    Status st = (*session)->run();
    if (!st.ok()) return from_status(st, (where + "run").c_str());

    for (size_t j = 0; j < outputs->size(); ++j) {
      if (j >= static_cast<size_t>(proto.graph().output_size()))
        return outcome(CaseResult::kFail, where + "more output_*.pb files than graph outputs");
      const std::string& name = proto.graph().output(static_cast<int>(j)).name();
      auto view = (*session)->output(name);
      if (!view.ok()) return from_status(view.status(), (where + "output").c_str());
      std::string diff = compare_output(name, *view, *(*outputs)[j].info, options);
      if (!diff.empty()) return outcome(CaseResult::kFail, where + diff);
    }
  }
  return outcome(CaseResult::kPass, "");
}

}  // namespace synet
