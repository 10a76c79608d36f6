#include "onnx_tensor.h"

#include <bit>
#include <cstring>
#include <fstream>
#include <vector>

#include "str_cat.h"

namespace synet {

static_assert(std::endian::native == std::endian::little,
              "ONNX raw_data is little-endian; a big-endian host needs byte swapping here");

namespace {

// Largest constant we accept; ONNX files cannot hold more than 2 GiB inline anyway.
constexpr int64_t kMaxConstantBytes = int64_t{1} << 34;

Expected<std::string> read_external(const onnx::TensorProto& t, std::string_view what,
                                    const std::string& base_dir, size_t expected_bytes) {
  std::string location;
  int64_t offset = 0;
  int64_t length = -1;
  for (const auto& kv : t.external_data()) {
    if (kv.key() == "location") {
      location = kv.value();
    } else if (kv.key() == "offset" || kv.key() == "length") {
      char* end = nullptr;
      long long v = std::strtoll(kv.value().c_str(), &end, 10);
      if (kv.value().empty() || *end != '\0' || v < 0)
        return InvalidModel(cat(what, ": external_data ", kv.key(), " '", kv.value(), "' is not a non-negative integer"));
      (kv.key() == "offset" ? offset : length) = v;
    }
  }
  if (base_dir.empty())
    return Unsupported(cat(what, ": data is stored in external file '", location,
                           "'; import the model from its file (not from memory) so the file can be found"));
  if (location.empty()) return InvalidModel(cat(what, ": external data without a 'location'"));
  // Confine reads to the model's directory: a model must not read arbitrary files.
  if (location.front() == '/' || location.find("..") != std::string::npos)
    return Unsupported(cat(what, ": external data location '", location,
                           "' must be a relative path inside the model's directory"));
  if (length >= 0 && static_cast<size_t>(length) != expected_bytes)
    return InvalidModel(cat(what, ": external data length ", length, " but dims need ", expected_bytes, " bytes"));
  std::string path = base_dir + "/" + location;
  std::ifstream f(path, std::ios::binary);
  if (!f) return IoError(cat(what, ": cannot open external data file '", path, "'"));
  f.seekg(0, std::ios::end);
  int64_t size = static_cast<int64_t>(f.tellg());
  if (offset > size || size - offset < static_cast<int64_t>(expected_bytes))
    return InvalidModel(cat(what, ": external data file '", path, "' (", size, " bytes) is too short for ",
                            expected_bytes, " bytes at offset ", offset));
  std::string bytes(expected_bytes, '\0');
  f.seekg(offset);
  f.read(bytes.data(), static_cast<std::streamsize>(expected_bytes));
  if (!f) return IoError(cat(what, ": reading external data file '", path, "' failed"));
  return bytes;
}

template <class Dst, class Field>
Status copy_typed(const Field& field, int64_t numel, std::string_view what, const char* field_name,
                  std::vector<std::byte>* out) {
  if (static_cast<int64_t>(field.size()) != numel)
    return InvalidModel(cat(what, ": ", field_name, " has ", field.size(), " values but dims need ", numel));
  out->resize(static_cast<size_t>(numel) * sizeof(Dst));
  Dst* dst = reinterpret_cast<Dst*>(out->data());
  for (int64_t i = 0; i < numel; ++i) {
    dst[i] = static_cast<Dst>(field[static_cast<int>(i)]);
  }
  return {};
}

}  // namespace

const char* onnx_dtype_name(int32_t onnx_type) {
  if (onnx::TensorProto_DataType_IsValid(onnx_type))
    return onnx::TensorProto_DataType_Name(static_cast<onnx::TensorProto_DataType>(onnx_type)).c_str();
  return "INVALID";
}

Expected<DType> dtype_from_onnx(int32_t onnx_type, std::string_view what) {
  switch (onnx_type) {
    case onnx::TensorProto::FLOAT: return DType::kFloat32;
    case onnx::TensorProto::INT64: return DType::kInt64;
    case onnx::TensorProto::INT32: return DType::kInt32;
    case onnx::TensorProto::UINT8: return DType::kUint8;
    case onnx::TensorProto::INT8: return DType::kInt8;
    case onnx::TensorProto::BOOL: return DType::kBool;
    default: break;
  }
  return Unsupported(cat(what, ": element type ", onnx_dtype_name(onnx_type), " (", onnx_type,
                         ") is not supported; SyNeT-RT handles float32, int64, int32, uint8, int8 and bool"
                         " (re-export float16/double models as float32)"));
}

Expected<int32_t> add_tensor_proto(const onnx::TensorProto& t, const std::string& name, std::string_view what,
                                   const std::string& base_dir, Graph* g) {
  SYNET_ASSIGN_OR_RETURN(DType dtype, dtype_from_onnx(t.data_type(), what));
  if (t.dims_size() > kMaxRank) return Unsupported(cat(what, ": rank ", t.dims_size(), " exceeds ", kMaxRank));
  if (t.has_segment()) return Unsupported(cat(what, ": segmented tensors are not supported"));
  Shape shape;
  int64_t numel = 1;
  for (int i = 0; i < t.dims_size(); ++i) {
    int64_t d = t.dims(i);
    if (d < 0) return InvalidModel(cat(what, ": negative dim ", d));
    shape[shape.rank++] = d;
    if (d != 0 && numel > kMaxConstantBytes / d) return InvalidModel(cat(what, ": too many elements"));
    numel *= d;
  }
  const size_t esize = dtype_size(dtype);
  if (numel > kMaxConstantBytes / static_cast<int64_t>(esize)) return InvalidModel(cat(what, ": too many elements"));
  const size_t nbytes = static_cast<size_t>(numel) * esize;

  if (t.data_location() == onnx::TensorProto::EXTERNAL) {
    SYNET_ASSIGN_OR_RETURN(std::string bytes, read_external(t, what, base_dir, nbytes));
    return g->add_constant(name, dtype, shape, bytes.data());
  }
  if (t.has_raw_data()) {
    if (t.raw_data().size() != nbytes)
      return InvalidModel(cat(what, ": raw_data has ", t.raw_data().size(), " bytes but ", dtype_name(dtype), " ",
                              shape.to_string(), " needs ", nbytes));
    return g->add_constant(name, dtype, shape, t.raw_data().data());
  }
  std::vector<std::byte> buf;
  switch (t.data_type()) {
    case onnx::TensorProto::FLOAT:
      SYNET_RETURN_IF_ERROR(copy_typed<float>(t.float_data(), numel, what, "float_data", &buf));
      break;
    case onnx::TensorProto::INT64:
      SYNET_RETURN_IF_ERROR(copy_typed<int64_t>(t.int64_data(), numel, what, "int64_data", &buf));
      break;
    case onnx::TensorProto::INT32:
      SYNET_RETURN_IF_ERROR(copy_typed<int32_t>(t.int32_data(), numel, what, "int32_data", &buf));
      break;
    case onnx::TensorProto::UINT8:
      SYNET_RETURN_IF_ERROR(copy_typed<uint8_t>(t.int32_data(), numel, what, "int32_data", &buf));
      break;
    case onnx::TensorProto::INT8:
      SYNET_RETURN_IF_ERROR(copy_typed<int8_t>(t.int32_data(), numel, what, "int32_data", &buf));
      break;
    case onnx::TensorProto::BOOL:
      SYNET_RETURN_IF_ERROR(copy_typed<uint8_t>(t.int32_data(), numel, what, "int32_data", &buf));
      for (std::byte& b : buf) b = (b != std::byte{0}) ? std::byte{1} : std::byte{0};
      break;
    default:
      return Internal(cat(what, ": unhandled dtype"));
  }
  return g->add_constant(name, dtype, shape, buf.data());
}

}  // namespace synet
