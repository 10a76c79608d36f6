// Cast, Shape, ConstantOfShape, Range: the shape-glue ops the importer folds,
// kept runnable for folding itself and for graphs that keep one.
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "ops/tensor/tensor_common.h"
#include "ops/tensor/tensor_defs.h"
#include "ref/cast_ref.h"
#include "str_cat.h"

namespace synet::tensor {

namespace {

// ---- Cast ----

// ONNX TensorProto.DataType values.
bool dtype_from_onnx(int64_t onnx, DType* out) {
  switch (onnx) {
    case 1: *out = DType::kFloat32; return true;
    case 2: *out = DType::kUint8; return true;
    case 3: *out = DType::kInt8; return true;
    case 6: *out = DType::kInt32; return true;
    case 7: *out = DType::kInt64; return true;
    case 9: *out = DType::kBool; return true;
    default: return false;
  }
}

Status infer_cast(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"to", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "input"));
  if (v.node.find_attr("to") == nullptr) return InvalidModel(cat(v.where(), "required attribute 'to' is missing"));
  const int64_t to = v.node.attr_int("to", 0);
  DType t;
  if (!dtype_from_onnx(to, &t))
    return Unsupported(cat(v.where(), "attribute 'to' = ", to,
                           " is not a supported ONNX type (FLOAT=1, UINT8=2, INT8=3, INT32=6, INT64=7, BOOL=9)"));
  set_output(v, 0, t, v.input(0)->shape);
  return {};
}

class CastKernel final : public Kernel {
 public:
  explicit CastKernel(const NodeView& v) : from_(v.input(0)->dtype), to_(v.outputs[0]->dtype) {}
  const char* name() const override { return "cast_ref"; }
  Status run(const KernelArgs& args) override {
    const TensorRef& out = args.outputs[0];
    if (from_ == to_) {
      if (out.data != args.inputs[0].data && out.numel() > 0)
        std::memcpy(out.data, args.inputs[0].data, static_cast<size_t>(out.numel()) * dtype_size(to_));
      return {};
    }
    if (!ref::cast_ref(from_, to_, args.inputs[0].data, out.data, out.numel(), args.pool))
      return Internal("cast_ref: unexpected dtype pair");
    return {};
  }

 private:
  DType from_, to_;
};

Expected<std::unique_ptr<Kernel>> create_cast(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_cast));
  return make_kernel<CastKernel>(v);
}

// ---- Shape ----

// ONNX opset-15 start/end: negative counts from the back, then clamp to [0, rank].
void shape_range(const NodeView& v, int rank, int64_t* begin, int64_t* end) {
  auto clampi = [rank](int64_t x) {
    if (x < 0) x += rank;
    return x < 0 ? int64_t{0} : (x > rank ? int64_t{rank} : x);
  };
  *begin = clampi(v.node.attr_int("start", 0));
  *end = clampi(v.node.attr_int("end", rank));
  if (*end < *begin) *end = *begin;
}

Status infer_shape(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"start", AttrType::kInt}, {"end", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "data"));
  int64_t b, e;
  shape_range(v, v.input(0)->shape.rank, &b, &e);
  set_output(v, 0, DType::kInt64, Shape{e - b});
  return {};
}

class ShapeKernel final : public Kernel {
 public:
  explicit ShapeKernel(const NodeView& v) {
    int64_t b, e;
    shape_range(v, v.input(0)->shape.rank, &b, &e);
    for (int64_t i = b; i < e; ++i) dims_[static_cast<size_t>(n_++)] = v.input(0)->shape[static_cast<int>(i)];
  }
  const char* name() const override { return "shape_ref"; }
  Status run(const KernelArgs& args) override {
    int64_t* out = args.outputs[0].as<int64_t>();
    for (int i = 0; i < n_; ++i) out[i] = dims_[static_cast<size_t>(i)];
    return {};
  }

 private:
  std::array<int64_t, kMaxRank> dims_{};
  int n_ = 0;
};

Expected<std::unique_ptr<Kernel>> create_shape(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_shape));
  return make_kernel<ShapeKernel>(v);
}

// ---- ConstantOfShape ----

Status infer_constant_of_shape(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(
      v, {{"value_dtype", AttrType::kInt}, {"value", AttrType::kFloat}, {"value_int", AttrType::kInt}}));
  SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> dims, const_ints(v, 0, "input"));
  SYNET_ASSIGN_OR_RETURN(Shape s, shape_from_ints(v, dims, "shape input"));
  const int64_t dt = v.node.attr_int("value_dtype", static_cast<int64_t>(DType::kFloat32));
  if (dt <= 0 || dt >= kDTypeCount)
    return InvalidModel(cat(v.where(), "attribute 'value_dtype' = ", dt, " is not a valid dtype"));
  set_output(v, 0, static_cast<DType>(dt), s);
  return {};
}

class ConstantOfShapeKernel final : public Kernel {
 public:
  explicit ConstantOfShapeKernel(const NodeView& v) : dtype_(v.outputs[0]->dtype) {
    const bool has_int = v.node.find_attr("value_int") != nullptr;
    const double f = has_int ? static_cast<double>(v.node.attr_int("value_int", 0)) : v.node.attr_float("value", 0.f);
    // Saturate a float value into int64 so odd models are not undefined behaviour.
    const int64_t i = has_int ? v.node.attr_int("value_int", 0)
                              : (std::isnan(f) ? 0
                                 : f <= -9.2e18 ? std::numeric_limits<int64_t>::min()
                                 : f >= 9.2e18  ? std::numeric_limits<int64_t>::max()
                                                : static_cast<int64_t>(f));
    switch (dtype_) {
      case DType::kFloat32: store(static_cast<float>(f)); break;
      case DType::kInt64: store(i); break;
      case DType::kInt32: store(static_cast<int32_t>(i)); break;
      case DType::kUint8: store(static_cast<uint8_t>(i)); break;
      case DType::kInt8: store(static_cast<int8_t>(i)); break;
      case DType::kBool: store(static_cast<uint8_t>((has_int ? i != 0 : f != 0.0) ? 1 : 0)); break;
      case DType::kUndefined: break;
    }
  }
  const char* name() const override { return "constant_of_shape_ref"; }
  Status run(const KernelArgs& args) override {
    const size_t es = dtype_size(dtype_);
    auto* out = static_cast<unsigned char*>(args.outputs[0].data);
    const int64_t n = args.outputs[0].numel();
    for (int64_t k = 0; k < n; ++k) std::memcpy(out + static_cast<size_t>(k) * es, value_, es);
    return {};
  }

 private:
  template <class T>
  void store(T x) {
    std::memcpy(value_, &x, sizeof(T));
  }
  DType dtype_;
  unsigned char value_[8] = {};
};

Expected<std::unique_ptr<Kernel>> create_constant_of_shape(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_constant_of_shape));
  return make_kernel<ConstantOfShapeKernel>(v);
}

// ---- Range ----

constexpr int64_t kMaxRangeElems = int64_t{1} << 32;

double scalar_at(const TensorInfo& t) {
  switch (t.dtype) {
    case DType::kFloat32: return static_cast<double>(t.as<float>()[0]);
    case DType::kInt64: return static_cast<double>(t.as<int64_t>()[0]);
    default: return static_cast<double>(t.as<int32_t>()[0]);
  }
}
int64_t int_at(const TensorInfo& t) {
  return t.dtype == DType::kInt64 ? t.as<int64_t>()[0] : static_cast<int64_t>(t.as<int32_t>()[0]);
}

Expected<int64_t> range_count(const NodeView& v) {
  const char* names[3] = {"start", "limit", "delta"};
  for (size_t i = 0; i < 3; ++i) {
    SYNET_RETURN_IF_ERROR(check_dtype(v, i, names[i], {DType::kFloat32, DType::kInt64, DType::kInt32}));
    const TensorInfo& t = *v.input(i);
    if (t.dtype != v.input(0)->dtype)
      return InvalidModel(cat(v.where(), "input ", i, " (", names[i], ") has dtype ", dtype_name(t.dtype),
                              " but start is ", dtype_name(v.input(0)->dtype)));
    if (t.shape.numel() != 1 || t.shape.rank > 1)
      return InvalidModel(cat(v.where(), "input ", i, " (", names[i], ") must be a scalar, got shape ",
                              t.shape.to_string()));
    if (!t.is_constant())
      return Unsupported(cat(v.where(), "input ", i, " (", names[i],
                             ") must be a constant so the output size is known at load time"));
  }
  if (v.input(0)->dtype == DType::kFloat32) {
    const double start = scalar_at(*v.input(0)), limit = scalar_at(*v.input(1)), delta = scalar_at(*v.input(2));
    if (delta == 0 || !std::isfinite(start) || !std::isfinite(limit) || !std::isfinite(delta))
      return InvalidModel(cat(v.where(), "start/limit/delta = ", start, "/", limit, "/", delta,
                              " do not define a finite range (delta must be non-zero)"));
    const double n = std::ceil((limit - start) / delta);
    if (n > static_cast<double>(kMaxRangeElems))
      return InvalidModel(cat(v.where(), "range of ", n, " elements is too large"));
    return n > 0 ? static_cast<int64_t>(n) : int64_t{0};
  }
  const int64_t start = int_at(*v.input(0)), limit = int_at(*v.input(1)), delta = int_at(*v.input(2));
  if (delta == 0) return InvalidModel(cat(v.where(), "input 2 (delta) must be non-zero"));
  if (delta > 0 ? limit <= start : limit >= start) return int64_t{0};
  // Unsigned arithmetic: |limit - start| can exceed INT64_MAX.
  const uint64_t span = delta > 0 ? static_cast<uint64_t>(limit) - static_cast<uint64_t>(start)
                                  : static_cast<uint64_t>(start) - static_cast<uint64_t>(limit);
  const uint64_t step = delta > 0 ? static_cast<uint64_t>(delta) : uint64_t{0} - static_cast<uint64_t>(delta);
  const uint64_t n = span / step + (span % step != 0 ? 1 : 0);
  if (n > static_cast<uint64_t>(kMaxRangeElems))
    return InvalidModel(cat(v.where(), "range of ", n, " elements is too large"));
  return static_cast<int64_t>(n);
}

Status infer_range(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 3, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  SYNET_ASSIGN_OR_RETURN(int64_t n, range_count(v));
  set_output(v, 0, v.input(0)->dtype, Shape{n});
  return {};
}

class RangeKernel final : public Kernel {
 public:
  explicit RangeKernel(const NodeView& v) : dtype_(v.input(0)->dtype) {
    if (dtype_ == DType::kFloat32) {
      fstart_ = v.input(0)->as<float>()[0];
      fdelta_ = v.input(2)->as<float>()[0];
    } else {
      istart_ = int_at(*v.input(0));
      idelta_ = int_at(*v.input(2));
    }
  }
  const char* name() const override { return "range_ref"; }
  Status run(const KernelArgs& args) override {
    const int64_t n = args.outputs[0].numel();
    // Accumulating (rather than start + i * delta) matches the ONNX reference.
    switch (dtype_) {
      case DType::kFloat32: {
        float* o = args.outputs[0].as<float>();
        float x = fstart_;
        for (int64_t i = 0; i < n; ++i, x += fdelta_) o[i] = x;
        break;
      }
      case DType::kInt64: {
        int64_t* o = args.outputs[0].as<int64_t>();
        for (int64_t i = 0; i < n; ++i) o[i] = value_at(i);
        break;
      }
      default: {
        int32_t* o = args.outputs[0].as<int32_t>();
        for (int64_t i = 0; i < n; ++i) o[i] = static_cast<int32_t>(value_at(i));
        break;
      }
    }
    return {};
  }

 private:
  // Unsigned: i * delta may pass INT64_MAX even though the result is in range.
  int64_t value_at(int64_t i) const {
    return static_cast<int64_t>(static_cast<uint64_t>(istart_) +
                                static_cast<uint64_t>(i) * static_cast<uint64_t>(idelta_));
  }
  DType dtype_;
  float fstart_ = 0, fdelta_ = 0;
  int64_t istart_ = 0, idelta_ = 0;
};

Expected<std::unique_ptr<Kernel>> create_range(const NodeView& v, const KernelConfig&) {
  SYNET_RETURN_IF_ERROR(revalidate(v, infer_range));
  return make_kernel<RangeKernel>(v);
}

}  // namespace

OpDef cast_def() { return OpDef{OpType::kCast, infer_cast, create_cast, nullptr, false, false}; }
OpDef shape_def() { return OpDef{OpType::kShape, infer_shape, create_shape, nullptr, false, false}; }
OpDef constant_of_shape_def() {
  return OpDef{OpType::kConstantOfShape, infer_constant_of_shape, create_constant_of_shape, nullptr, false, false};
}
OpDef range_def() { return OpDef{OpType::kRange, infer_range, create_range, nullptr, false, false}; }

}  // namespace synet::tensor
