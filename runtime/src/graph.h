// The in-memory model graph: what the deploy-file loader produces and what the
// offline ONNX importer builds and rewrites. Shapes are fully static.
//
// Tensors are identified by index into Graph::tensors; an optional op input
// that is absent (ONNX's empty name) is index -1. Constant data is either
// borrowed (points into an mmap'd deploy file, which the Model keeps alive) or
// owned by Graph::storage (importer-made constants).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "synet/status.h"
#include "synet/tensor_types.h"

namespace synet {

enum class TensorKind : uint8_t {
  kIntermediate = 0,  // produced and consumed inside the graph; lives in the arena
  kConstant = 1,      // weights and folded values; data != nullptr
  kInput = 2,         // a graph input, bound by the caller
};
constexpr uint8_t kTensorKindCount = 3;

struct TensorInfo {
  std::string name;
  DType dtype = DType::kUndefined;
  Shape shape;
  TensorKind kind = TensorKind::kIntermediate;
  const std::byte* data = nullptr;  // constants only; 64-byte aligned
  size_t nbytes() const { return static_cast<size_t>(shape.numel()) * dtype_size(dtype); }
  bool is_constant() const { return kind == TensorKind::kConstant; }
  template <class T>
  const T* as() const { return reinterpret_cast<const T*>(data); }
};

// Values are stored in the deploy file: append only, never renumber.
enum class AttrType : uint8_t { kInt = 1, kFloat = 2, kString = 3, kInts = 4, kFloats = 5 };

struct Attribute {
  std::string name;
  AttrType type = AttrType::kInt;
  int64_t i = 0;
  float f = 0.f;
  std::string s;
  std::vector<int64_t> ints;
  std::vector<float> floats;
};

// Operators the runtime executes. The ONNX importer maps ONNX op types onto
// these (dropping Identity/Dropout, folding shape glue, fusing patterns).
// Values are stored in the deploy file: append only, never renumber.
enum class OpType : uint16_t {
  kConv = 1,  // ONNX Conv; extended: optional 4th input `residual` (added
              // before the activation) and attribute `activation`
              // ("relu" | "clip" with `clip_min`/`clip_max` | "hardswish")
  kBatchNormalization,
  kRelu,
  kClip,
  kSigmoid,
  kHardSigmoid,
  kHardSwish,
  kErf,
  kGelu,  // fused from x*0.5*(1+erf(x/sqrt(2))); exact (erf) form
  kAdd,
  kSub,
  kMul,
  kDiv,
  kMaxPool,
  kAveragePool,
  kGlobalAveragePool,
  kResize,
  kConcat,
  kReshape,
  kFlatten,
  kTranspose,
  kSlice,
  kGather,
  kSqueeze,
  kUnsqueeze,
  kMatMul,
  kGemm,
  kSoftmax,
  kLayerNormalization,
  kReduceMean,
  kReduceSum,
  kReduceL2,
  kSqrt,
  kPow,
  kPad,
  kSplit,
  // Shape glue: normally folded away by the importer, kept runnable so that
  // folding can evaluate them and a graph that keeps one still runs.
  kShape,
  kCast,
  kConstantOfShape,
  kRange,
  kExpand,
  kEqual,
  kWhere,
  kNeg,
  kExp,
  kTanh,
  kReduceMax,
  kIdentity,
  kAttention,  // SyNeT-specific, fused by the importer from MatMul(Q, K^T) [*
               // scale] -> Softmax(-1) -> MatMul(., V): inputs Q [.., S_q, D],
               // K [.., S_k, D] (or [.., D, S_k] with `k_transposed` = 1),
               // V [.., S_k, D_v]; attribute `scale` (required)
  kQuantizeLinear,    // ONNX, per-tensor (the edges of INT8 islands)
  kDequantizeLinear,  // ONNX, per-tensor
  kQConv,  // SyNeT-specific INT8 convolution with fused requantisation: inputs
           // X uint8 NCHW, W int8 [M, C/group, kH, kW] (constant), scale
           // float [M] (constant), B float [M] (optional constant), residual
           // uint8 (optional, the output's shape); see ops/compute/qconv_op.cpp
  kQLinear,  // SyNeT-specific INT8 linear layer over the last axis (MatMul /
             // Gemm with a constant weight): inputs X uint8 [.., K], W int8
             // [F, K] (constant), scale float [F], B float [F] (optional),
             // residual uint8 (optional); see ops/compute/qlinear_op.cpp
  kResizeConv,  // SyNeT-specific Conv(Resize(X), W) + residual, factorised: a
                // PSP head's pooled branches (importer pass_fuse_resize_conv);
                // see ops/compute/resize_conv_op.cpp
  kCount  // keep last
};

const char* op_type_name(OpType op);            // "Conv", ...
// ONNX op type -> OpType; false if we have no such op.
bool op_type_from_onnx(std::string_view onnx_name, OpType* out);

struct Node {
  std::string name;
  OpType op = OpType::kIdentity;
  std::vector<int32_t> inputs;   // -1 = absent optional input
  std::vector<int32_t> outputs;
  std::vector<Attribute> attrs;

  const Attribute* find_attr(std::string_view attr_name) const;
  int64_t attr_int(std::string_view attr_name, int64_t fallback) const;
  float attr_float(std::string_view attr_name, float fallback) const;
  std::string attr_string(std::string_view attr_name, std::string_view fallback) const;
  // Empty vector when absent.
  std::vector<int64_t> attr_ints(std::string_view attr_name) const;
  std::vector<float> attr_floats(std::string_view attr_name) const;

  void set_attr_int(std::string_view attr_name, int64_t v);
  void set_attr_float(std::string_view attr_name, float v);
  void set_attr_string(std::string_view attr_name, std::string v);
  void set_attr_ints(std::string_view attr_name, std::vector<int64_t> v);
  void set_attr_floats(std::string_view attr_name, std::vector<float> v);
  void erase_attr(std::string_view attr_name);
};

// 64-byte aligned, owned byte storage (importer-made constants).
class AlignedBuffer {
 public:
  explicit AlignedBuffer(size_t nbytes);
  ~AlignedBuffer();
  AlignedBuffer(const AlignedBuffer&) = delete;
  AlignedBuffer& operator=(const AlignedBuffer&) = delete;
  std::byte* data() { return data_; }
  const std::byte* data() const { return data_; }
  size_t size() const { return size_; }

 private:
  std::byte* data_ = nullptr;
  size_t size_ = 0;
};

struct Graph {
  std::vector<TensorInfo> tensors;
  std::vector<Node> nodes;  // in execution (topological) order
  std::vector<int32_t> inputs;
  std::vector<int32_t> outputs;
  std::vector<std::pair<std::string, std::string>> metadata;  // free-form key/value
  std::vector<std::shared_ptr<AlignedBuffer>> storage;        // owned constant data

  // Adds a constant whose bytes are copied into owned, aligned storage.
  int32_t add_constant(std::string name, DType dtype, const Shape& shape, const void* bytes);
  int32_t add_tensor(std::string name, DType dtype, const Shape& shape, TensorKind kind);
  // -1 if absent.
  int32_t find_tensor(std::string_view name) const;
  std::string_view metadata_value(std::string_view key) const;  // "" if absent
};

}  // namespace synet
