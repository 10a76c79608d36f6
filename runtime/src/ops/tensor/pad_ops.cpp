// Pad (opset 11+ inputs pads / constant_value / axes; opset 2 attributes).
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/pad_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

struct PadSpec {
  ref::PadMode mode = ref::PadMode::kConstant;
  std::array<int64_t, kMaxRank> begin{};
  Shape out;
};

Expected<PadSpec> compute_pad(const NodeView& v) {
  const Shape& in = v.input(0)->shape;
  const int rank = in.rank;
  PadSpec spec;
  const std::string mode = v.node.attr_string("mode", "constant");
  if (mode == "constant") spec.mode = ref::PadMode::kConstant;
  else if (mode == "reflect") spec.mode = ref::PadMode::kReflect;
  else if (mode == "edge") spec.mode = ref::PadMode::kEdge;
  else return Unsupported(cat(v.where(), "attribute 'mode' = '", mode, "' is not supported (constant, reflect, edge)"));

  std::vector<int64_t> pads;
  if (v.num_inputs() > 1) {
    SYNET_ASSIGN_OR_RETURN(pads, const_ints(v, 1, "pads"));
  } else {
    if (v.node.find_attr("pads") == nullptr) return InvalidModel(cat(v.where(), "'pads' is required"));
    pads = v.node.attr_ints("pads");
  }
  std::vector<int64_t> axes;
  if (v.input(3) != nullptr) {
    SYNET_ASSIGN_OR_RETURN(axes, const_ints(v, 3, "axes"));
  } else {
    for (int d = 0; d < rank; ++d) axes.push_back(d);
  }
  if (pads.size() != 2 * axes.size())
    return InvalidModel(cat(v.where(), "'pads' has ", pads.size(), " entries; expected ", 2 * axes.size(),
                            " (begin and end for each of ", axes.size(), " axes)"));
  std::array<int64_t, kMaxRank> end{};
  std::array<bool, kMaxRank> seen{};
  const size_t n = axes.size();
  for (size_t i = 0; i < n; ++i) {
    SYNET_ASSIGN_OR_RETURN(int a, mark_axis(v, axes[i], rank, cat("axes[", i, "]"), seen));
    constexpr int64_t kMaxPad = int64_t{1} << 40;
    if (pads[i] > kMaxPad || pads[i] < -kMaxPad || pads[i + n] > kMaxPad || pads[i + n] < -kMaxPad)
      return InvalidModel(cat(v.where(), "pads for axis ", a, " (", pads[i], ", ", pads[i + n], ") are too large"));
    spec.begin[static_cast<size_t>(a)] = pads[i];
    end[static_cast<size_t>(a)] = pads[i + n];
  }
  spec.out = in;
  for (int d = 0; d < rank; ++d) {
    const size_t ud = static_cast<size_t>(d);
    spec.out[d] = in[d] + spec.begin[ud] + end[ud];
    if (spec.out[d] < 0)
      return InvalidModel(cat(v.where(), "pads (", spec.begin[ud], ", ", end[ud], ") on axis ", d, " of dimension ", in[d],
                              " give a negative output dimension"));
    if (spec.mode != ref::PadMode::kConstant && in[d] == 0 && spec.out[d] > 0)
      return InvalidModel(cat(v.where(), "mode '", mode, "' cannot pad axis ", d, ", which is empty in the input"));
  }
  SYNET_RETURN_IF_ERROR(check_shape(v, spec.out, "output"));
  return spec;
}

Status infer_pad(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 4, 1, 1));
  if (v.num_inputs() == 1) {
    SYNET_RETURN_IF_ERROR(check_attrs(
        v, {{"mode", AttrType::kString}, {"pads", AttrType::kInts}, {"value", AttrType::kFloat}}));
  } else {
    SYNET_RETURN_IF_ERROR(check_attrs(v, {{"mode", AttrType::kString}}));
  }
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  if (v.input(2) != nullptr) {
    SYNET_RETURN_IF_ERROR(require_input(v, 2, "constant_value"));
    const TensorInfo& c = *v.input(2);
    if (c.dtype != v.input(0)->dtype)
      return InvalidModel(cat(v.where(), "input 2 (constant_value) has dtype ", dtype_name(c.dtype), " but data is ",
                              dtype_name(v.input(0)->dtype)));
    if (c.shape.numel() != 1 || c.shape.rank > 1)
      return InvalidModel(cat(v.where(), "input 2 (constant_value) must be a scalar, got shape ", c.shape.to_string()));
  }
  SYNET_ASSIGN_OR_RETURN(PadSpec spec, compute_pad(v));
  set_output(v, 0, v.input(0)->dtype, spec.out);
  return {};
}

// The opset-2 float `value` attribute converted to the data's element type.
void value_bytes(DType t, float f, unsigned char* out) {
  auto put = [out](auto x) { std::memcpy(out, &x, sizeof(x)); };
  const bool finite = std::isfinite(f) && std::fabs(f) < 9e18f;
  const int64_t i = finite ? static_cast<int64_t>(f) : 0;
  switch (t) {
    case DType::kFloat32: put(f); break;
    case DType::kInt64: put(i); break;
    case DType::kInt32: put(static_cast<int32_t>(i)); break;
    case DType::kUint8: put(static_cast<uint8_t>(i)); break;
    case DType::kInt8: put(static_cast<int8_t>(i)); break;
    case DType::kBool: put(static_cast<uint8_t>(f != 0.f ? 1 : 0)); break;
    case DType::kUndefined: break;
  }
}

class PadKernel final : public Kernel {
 public:
  PadKernel(const NodeView& v, const PadSpec& spec) {
    const Shape& in = v.input(0)->shape;
    p_.mode = spec.mode;
    p_.elem_size = dtype_size(v.input(0)->dtype);
    p_.rank = in.rank == 0 ? 1 : in.rank;
    for (int d = 0; d < p_.rank; ++d) {
      const size_t ud = static_cast<size_t>(d);
      p_.in_dims[ud] = in.rank == 0 ? 1 : in[d];
      p_.out_dims[ud] = in.rank == 0 ? 1 : spec.out[d];
      p_.begin[ud] = spec.begin[ud];
    }
    const TensorInfo* c = v.input(2);
    if (c != nullptr && c->is_constant()) {
      std::memcpy(value_, c->data, p_.elem_size);
    } else if (c != nullptr) {
      runtime_value_ = true;
    } else {
      value_bytes(v.input(0)->dtype, v.node.attr_float("value", 0.f), value_);
    }
  }
  const char* name() const override { return "pad_ref"; }
  Status run(const KernelArgs& args) override {
    const void* value = value_;
    if (runtime_value_ && args.inputs.size() > 2 && args.inputs[2].present()) value = args.inputs[2].data;
    ref::pad_ref(p_, args.inputs[0].data, value, args.outputs[0].data, args.pool);
    return {};
  }

 private:
  ref::PadParams p_;
  unsigned char value_[8] = {};
  bool runtime_value_ = false;
};

Expected<std::unique_ptr<Kernel>> create_pad(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_pad));
  SYNET_ASSIGN_OR_RETURN(PadSpec spec, compute_pad(v));
  return make_kernel<PadKernel>(v, spec);
}

}  // namespace

OpDef pad_def() { return OpDef{OpType::kPad, infer_pad, create_pad, nullptr, false, false}; }

}  // namespace synet::tensor
