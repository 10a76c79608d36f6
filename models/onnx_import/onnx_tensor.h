// ONNX TensorProto -> Graph constant.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include <onnx/onnx_pb.h>

#include "graph.h"
#include "synet/status.h"

namespace synet {

// The synet dtype for an ONNX TensorProto::DataType; Unsupported (naming
// `what` and the ONNX type) for types the runtime has no kernels for.
Expected<DType> dtype_from_onnx(int32_t onnx_type, std::string_view what);
const char* onnx_dtype_name(int32_t onnx_type);

// Decodes `t` (raw_data, typed fields, or external data relative to
// `base_dir`; empty base_dir = external data unsupported) and adds it to `g`
// as a constant named `name`. `what` describes the tensor in errors, e.g.
// "initializer 'conv1.weight'".
Expected<int32_t> add_tensor_proto(const onnx::TensorProto& t, const std::string& name,
                                   std::string_view what, const std::string& base_dir, Graph* g);

}  // namespace synet
