// Parsing an ONNX file's bytes and checking its header (IR version, opsets).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>

#include <onnx/onnx_pb.h>

#include "synet/status.h"

namespace synet {

constexpr int64_t kMinOnnxOpset = 11;
constexpr int64_t kMaxOnnxOpset = 17;

// Parses `bytes` as a ModelProto; InvalidModel for anything protobuf rejects
// (garbage, truncation). Accepts files up to protobuf's 2 GiB limit.
Expected<std::unique_ptr<onnx::ModelProto>> parse_onnx_model(std::span<const std::byte> bytes);

// The default-domain opset of `model`, after checking it is in
// [kMinOnnxOpset, kMaxOnnxOpset] and the IR version is one we understand.
Expected<int64_t> check_onnx_header(const onnx::ModelProto& model);

// True for "" and "ai.onnx", the two spellings of ONNX's default domain.
bool is_default_onnx_domain(const std::string& domain);

}  // namespace synet
