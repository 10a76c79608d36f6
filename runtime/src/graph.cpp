#include "graph.h"

#include "platform/large_buffer.h"

#include <cstdlib>
#include <cstring>
#include <new>

namespace synet {

namespace {
struct OpName {
  OpType op;
  const char* name;
};
// The runtime name of each op equals its ONNX op type (Gelu is ONNX's opset-20
// name for the op we fuse).
constexpr OpName kOpNames[] = {
    {OpType::kConv, "Conv"},
    {OpType::kBatchNormalization, "BatchNormalization"},
    {OpType::kRelu, "Relu"},
    {OpType::kClip, "Clip"},
    {OpType::kSigmoid, "Sigmoid"},
    {OpType::kHardSigmoid, "HardSigmoid"},
    {OpType::kHardSwish, "HardSwish"},
    {OpType::kErf, "Erf"},
    {OpType::kGelu, "Gelu"},
    {OpType::kAdd, "Add"},
    {OpType::kSub, "Sub"},
    {OpType::kMul, "Mul"},
    {OpType::kDiv, "Div"},
    {OpType::kMaxPool, "MaxPool"},
    {OpType::kAveragePool, "AveragePool"},
    {OpType::kGlobalAveragePool, "GlobalAveragePool"},
    {OpType::kResize, "Resize"},
    {OpType::kConcat, "Concat"},
    {OpType::kReshape, "Reshape"},
    {OpType::kFlatten, "Flatten"},
    {OpType::kTranspose, "Transpose"},
    {OpType::kSlice, "Slice"},
    {OpType::kGather, "Gather"},
    {OpType::kSqueeze, "Squeeze"},
    {OpType::kUnsqueeze, "Unsqueeze"},
    {OpType::kMatMul, "MatMul"},
    {OpType::kGemm, "Gemm"},
    {OpType::kSoftmax, "Softmax"},
    {OpType::kLayerNormalization, "LayerNormalization"},
    {OpType::kReduceMean, "ReduceMean"},
    {OpType::kReduceSum, "ReduceSum"},
    {OpType::kReduceL2, "ReduceL2"},
    {OpType::kSqrt, "Sqrt"},
    {OpType::kPow, "Pow"},
    {OpType::kPad, "Pad"},
    {OpType::kSplit, "Split"},
    {OpType::kShape, "Shape"},
    {OpType::kCast, "Cast"},
    {OpType::kConstantOfShape, "ConstantOfShape"},
    {OpType::kRange, "Range"},
    {OpType::kExpand, "Expand"},
    {OpType::kEqual, "Equal"},
    {OpType::kWhere, "Where"},
    {OpType::kNeg, "Neg"},
    {OpType::kExp, "Exp"},
    {OpType::kTanh, "Tanh"},
    {OpType::kReduceMax, "ReduceMax"},
    {OpType::kIdentity, "Identity"},
    {OpType::kAttention, "Attention"},
    {OpType::kQuantizeLinear, "QuantizeLinear"},
    {OpType::kDequantizeLinear, "DequantizeLinear"},
    {OpType::kQConv, "QConv"},
    {OpType::kQLinear, "QLinear"},
    {OpType::kResizeConv, "ResizeConv"},
};
}  // namespace

const char* op_type_name(OpType op) {
  for (const auto& e : kOpNames)
    if (e.op == op) return e.name;
  return "Unknown";
}

bool op_type_from_onnx(std::string_view onnx_name, OpType* out) {
  for (const auto& e : kOpNames) {
    if (onnx_name == e.name) {
      *out = e.op;
      return true;
    }
  }
  return false;
}

const Attribute* Node::find_attr(std::string_view attr_name) const {
  for (const auto& a : attrs)
    if (a.name == attr_name) return &a;
  return nullptr;
}

int64_t Node::attr_int(std::string_view attr_name, int64_t fallback) const {
  const Attribute* a = find_attr(attr_name);
  return (a && a->type == AttrType::kInt) ? a->i : fallback;
}

float Node::attr_float(std::string_view attr_name, float fallback) const {
  const Attribute* a = find_attr(attr_name);
  return (a && a->type == AttrType::kFloat) ? a->f : fallback;
}

std::string Node::attr_string(std::string_view attr_name, std::string_view fallback) const {
  const Attribute* a = find_attr(attr_name);
  return (a && a->type == AttrType::kString) ? a->s : std::string(fallback);
}

std::vector<int64_t> Node::attr_ints(std::string_view attr_name) const {
  const Attribute* a = find_attr(attr_name);
  return (a && a->type == AttrType::kInts) ? a->ints : std::vector<int64_t>{};
}

std::vector<float> Node::attr_floats(std::string_view attr_name) const {
  const Attribute* a = find_attr(attr_name);
  return (a && a->type == AttrType::kFloats) ? a->floats : std::vector<float>{};
}

namespace {
Attribute& upsert(std::vector<Attribute>& attrs, std::string_view name, AttrType type) {
  for (auto& a : attrs) {
    if (a.name == name) {
      a = Attribute{};
      a.name = std::string(name);
      a.type = type;
      return a;
    }
  }
  attrs.push_back(Attribute{});
  attrs.back().name = std::string(name);
  attrs.back().type = type;
  return attrs.back();
}
}  // namespace

void Node::set_attr_int(std::string_view n, int64_t v) { upsert(attrs, n, AttrType::kInt).i = v; }
void Node::set_attr_float(std::string_view n, float v) { upsert(attrs, n, AttrType::kFloat).f = v; }
void Node::set_attr_string(std::string_view n, std::string v) { upsert(attrs, n, AttrType::kString).s = std::move(v); }
void Node::set_attr_ints(std::string_view n, std::vector<int64_t> v) { upsert(attrs, n, AttrType::kInts).ints = std::move(v); }
void Node::set_attr_floats(std::string_view n, std::vector<float> v) { upsert(attrs, n, AttrType::kFloats).floats = std::move(v); }
void Node::erase_attr(std::string_view n) {
  for (size_t i = 0; i < attrs.size(); ++i) {
    if (attrs[i].name == n) {
      attrs.erase(attrs.begin() + static_cast<std::ptrdiff_t>(i));
      return;
    }
  }
}

namespace {

// Round up so every buffer is whole 64-byte lines; keep >= 64 so a zero-size
// tensor still gets a distinct, aligned address.
size_t padded_bytes(size_t nbytes) {
  const size_t padded = ((nbytes + 63) / 64) * 64;
  return padded == 0 ? 64 : padded;
}

}  // namespace

AlignedBuffer::AlignedBuffer(size_t nbytes) : size_(nbytes) {
  // Large buffers (the arena, big constants) on huge pages where the OS has
  // them; throws std::bad_alloc (offline/load-time path only).
  data_ = static_cast<std::byte*>(large_buffer_alloc(padded_bytes(nbytes)));
  std::memset(data_, 0, padded_bytes(nbytes));
}

AlignedBuffer::~AlignedBuffer() { large_buffer_free(data_, padded_bytes(size_)); }

int32_t Graph::add_constant(std::string name, DType dtype, const Shape& shape, const void* bytes) {
  TensorInfo t;
  t.name = std::move(name);
  t.dtype = dtype;
  t.shape = shape;
  t.kind = TensorKind::kConstant;
  auto buf = std::make_shared<AlignedBuffer>(t.nbytes());
  if (t.nbytes() > 0 && bytes != nullptr) std::memcpy(buf->data(), bytes, t.nbytes());
  t.data = buf->data();
  storage.push_back(std::move(buf));
  tensors.push_back(std::move(t));
  return static_cast<int32_t>(tensors.size() - 1);
}

int32_t Graph::add_tensor(std::string name, DType dtype, const Shape& shape, TensorKind kind) {
  TensorInfo t;
  t.name = std::move(name);
  t.dtype = dtype;
  t.shape = shape;
  t.kind = kind;
  tensors.push_back(std::move(t));
  return static_cast<int32_t>(tensors.size() - 1);
}

int32_t Graph::find_tensor(std::string_view name) const {
  for (size_t i = 0; i < tensors.size(); ++i)
    if (tensors[i].name == name) return static_cast<int32_t>(i);
  return -1;
}

std::string_view Graph::metadata_value(std::string_view key) const {
  for (const auto& kv : metadata)
    if (kv.first == key) return kv.second;
  return {};
}

}  // namespace synet
