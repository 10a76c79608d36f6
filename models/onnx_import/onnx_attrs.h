// ONNX NodeProto attributes -> synet Attribute, with the per-op, per-opset
// translations our op semantics need.
#pragma once

#include <cstdint>
#include <string_view>

#include <onnx/onnx_pb.h>

#include "graph.h"
#include "synet/status.h"

namespace synet {

// "node 'X' (op 'Conv', opset 13)" — the ONNX-side description used in errors.
std::string onnx_node_desc(const onnx::NodeProto& node, std::string_view name, int64_t opset);

// Converts node's attributes into out->attrs (out->op and out->name set).
Status convert_attributes(const onnx::NodeProto& node, int64_t opset, Node* out);

}  // namespace synet
