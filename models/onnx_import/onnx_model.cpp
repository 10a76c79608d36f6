#include "onnx_model.h"

#include <climits>

#include <google/protobuf/io/coded_stream.h>

#include "str_cat.h"

namespace synet {

bool is_default_onnx_domain(const std::string& domain) { return domain.empty() || domain == "ai.onnx"; }

Expected<std::unique_ptr<onnx::ModelProto>> parse_onnx_model(std::span<const std::byte> bytes) {
  if (bytes.empty()) return InvalidModel("ONNX model is empty (0 bytes)");
  if (bytes.size() > static_cast<size_t>(INT_MAX))
    return Unsupported(cat("ONNX model is ", bytes.size(),
                           " bytes; protobuf cannot parse more than 2 GiB: export the weights as external data"));
  auto model = std::make_unique<onnx::ModelProto>();
  google::protobuf::io::CodedInputStream in(reinterpret_cast<const uint8_t*>(bytes.data()),
                                            static_cast<int>(bytes.size()));
  // Older protobuf releases default to a 64 MiB cap, too small for big backbones.
  in.SetTotalBytesLimit(INT_MAX);
  if (!model->ParseFromCodedStream(&in) || !in.ConsumedEntireMessage())
    return InvalidModel(cat("not a valid ONNX model: protobuf parsing failed after reading ", in.CurrentPosition(),
                            " of ", bytes.size(), " bytes (file truncated or not an .onnx file?)"));
  if (!model->has_graph()) return InvalidModel("ONNX model has no graph");
  return model;
}

Expected<int64_t> check_onnx_header(const onnx::ModelProto& model) {
  // IR 3 introduced opset_import; without it opsets are undefined.
  if (model.ir_version() < 3)
    return Unsupported(cat("ONNX IR version ", model.ir_version(), " is too old (need >= 3); re-export the model"));
  int64_t opset = -1;
  for (const auto& op : model.opset_import()) {
    if (is_default_onnx_domain(op.domain())) opset = op.version();
  }
  if (opset < 0) return InvalidModel("ONNX model declares no opset for the default ('ai.onnx') domain");
  if (opset < kMinOnnxOpset || opset > kMaxOnnxOpset)
    return Unsupported(cat("ONNX opset ", opset, " is not supported (supported: ", kMinOnnxOpset, "..", kMaxOnnxOpset,
                           "); re-export with e.g. torch.onnx.export(..., opset_version=13)"));
  return opset;
}

}  // namespace synet
