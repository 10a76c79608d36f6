#include "onnx_attrs.h"

#include "onnx_model.h"
#include "onnx_tensor.h"
#include "str_cat.h"

namespace synet {

namespace {

const char* attr_type_name(onnx::AttributeProto::AttributeType t) {
  return onnx::AttributeProto_AttributeType_IsValid(t) ? onnx::AttributeProto_AttributeType_Name(t).c_str()
                                                        : "UNDEFINED";
}

// ConstantOfShape's `value` is a one-element TENSOR; we store its dtype and
// value as plain attributes so the deploy file needs no tensor attributes.
Status convert_constant_of_shape_value(const onnx::AttributeProto& a, const std::string& desc, Node* out) {
  Graph scratch;
  SYNET_ASSIGN_OR_RETURN(int32_t t, add_tensor_proto(a.t(), "value", cat(desc, ": attribute 'value'"), "", &scratch));
  const TensorInfo& v = scratch.tensors[static_cast<size_t>(t)];
  if (v.shape.numel() != 1)
    return InvalidModel(cat(desc, ": attribute 'value' must hold exactly one element, got shape ", v.shape.to_string()));
  out->set_attr_int("value_dtype", static_cast<int64_t>(v.dtype));
  switch (v.dtype) {
    case DType::kFloat32: out->set_attr_float("value", *v.as<float>()); break;
    case DType::kInt64: out->set_attr_int("value_int", *v.as<int64_t>()); break;
    case DType::kInt32: out->set_attr_int("value_int", *v.as<int32_t>()); break;
    case DType::kInt8: out->set_attr_int("value_int", *v.as<int8_t>()); break;
    case DType::kUint8:
    case DType::kBool: out->set_attr_int("value_int", *v.as<uint8_t>()); break;
    case DType::kUndefined: return Internal(cat(desc, ": undefined value dtype"));
  }
  return {};
}

}  // namespace

std::string onnx_node_desc(const onnx::NodeProto& node, std::string_view name, int64_t opset) {
  std::string op = is_default_onnx_domain(node.domain()) ? node.op_type() : cat(node.domain(), "::", node.op_type());
  return cat("node '", name, "' (op '", op, "', opset ", opset, ")");
}

Status convert_attributes(const onnx::NodeProto& node, int64_t opset, Node* out) {
  const std::string desc = onnx_node_desc(node, out->name, opset);
  bool has_value = false;
  for (const auto& a : node.attribute()) {
    if (!a.ref_attr_name().empty())
      return Unsupported(cat(desc, ": attribute '", a.name(), "' refers to a function attribute; not supported"));
    if (out->find_attr(a.name()) != nullptr)
      return InvalidModel(cat(desc, ": attribute '", a.name(), "' appears twice"));
    Attribute attr;
    attr.name = a.name();
    switch (a.type()) {
      case onnx::AttributeProto::INT: attr.type = AttrType::kInt; attr.i = a.i(); break;
      case onnx::AttributeProto::FLOAT: attr.type = AttrType::kFloat; attr.f = a.f(); break;
      case onnx::AttributeProto::STRING: attr.type = AttrType::kString; attr.s = a.s(); break;
      case onnx::AttributeProto::INTS:
        attr.type = AttrType::kInts;
        attr.ints.assign(a.ints().begin(), a.ints().end());
        break;
      case onnx::AttributeProto::FLOATS:
        attr.type = AttrType::kFloats;
        attr.floats.assign(a.floats().begin(), a.floats().end());
        break;
      case onnx::AttributeProto::TENSOR:
        if (out->op == OpType::kConstantOfShape && a.name() == "value") {
          SYNET_RETURN_IF_ERROR(convert_constant_of_shape_value(a, desc, out));
          has_value = true;
          continue;
        }
        [[fallthrough]];
      default:
        return Unsupported(cat(desc, ": attribute '", a.name(), "' of type ", attr_type_name(a.type()),
                               " is not supported"));
    }
    out->attrs.push_back(std::move(attr));
  }

  // Per-op opset translation into the runtime's (opset-independent) semantics.
  switch (out->op) {
    case OpType::kSoftmax:
      // Before opset 13 Softmax flattened to 2-D at `axis` (default 1).
      if (opset < 13) out->set_attr_int("legacy_axis_flatten", 1);
      break;
    case OpType::kConstantOfShape:
      if (!has_value) {  // ONNX default: float32 zero
        out->set_attr_int("value_dtype", static_cast<int64_t>(DType::kFloat32));
        out->set_attr_float("value", 0.f);
      }
      break;
    default:
      break;
  }
  return {};
}

}  // namespace synet
