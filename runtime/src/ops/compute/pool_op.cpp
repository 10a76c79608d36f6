// MaxPool, AveragePool (2-D, NCHW) and GlobalAveragePool (any spatial rank).
// MaxPool also takes uint8 (ONNX allows it since opset 12): the levels of an
// INT8 island, pooled exactly (common/qmaxpool.h).
#include <algorithm>
#include <string>

#include "common/qmaxpool.h"
#include "common/vecops_run.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/spatial.h"
#include "ref/pool_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

Expected<PoolParams> parse_pool(const NodeView& v, bool is_max) {
  if (is_max) {
    SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 2));
    SYNET_RETURN_IF_ERROR(check_attrs(v, {{"auto_pad", AttrType::kString},
                                          {"ceil_mode", AttrType::kInt},
                                          {"dilations", AttrType::kInts},
                                          {"kernel_shape", AttrType::kInts},
                                          {"pads", AttrType::kInts},
                                          {"storage_order", AttrType::kInt},
                                          {"strides", AttrType::kInts}}));
    SYNET_RETURN_IF_ERROR(reject_extra_outputs(v, 1, "Indices"));
    const int64_t order = v.node.attr_int("storage_order", 0);
    if (order != 0)
      return Unsupported(cat(v.where(), "attribute 'storage_order' = ", order, " is not supported (only 0)"));
  } else {
    SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
    SYNET_RETURN_IF_ERROR(check_attrs(v, {{"auto_pad", AttrType::kString},
                                          {"ceil_mode", AttrType::kInt},
                                          {"count_include_pad", AttrType::kInt},
                                          {"dilations", AttrType::kInts},
                                          {"kernel_shape", AttrType::kInts},
                                          {"pads", AttrType::kInts},
                                          {"strides", AttrType::kInts}}));
  }
  if (!(is_max && v.input(0) != nullptr && v.input(0)->dtype == DType::kUint8))
    SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
  const Shape& xs = v.input(0)->shape;
  if (xs.rank != 4)
    return Unsupported(cat(v.where(), "input X has shape ", xs.to_string(),
                           "; only 2-D pooling (rank-4 NCHW input) is supported"));
  const Attribute* ks = v.node.find_attr("kernel_shape");
  if (ks == nullptr) return InvalidModel(cat(v.where(), "required attribute 'kernel_shape' is missing"));
  int64_t kernel[2];
  SYNET_RETURN_IF_ERROR(read_pair(v, "kernel_shape", 1, kernel));

  WindowOptions opts;
  opts.allow_ceil_mode = true;
  opts.pads_smaller_than_kernel = true;
  Window2D w;
  SYNET_RETURN_IF_ERROR(resolve_window(v, xs[2], xs[3], kernel, opts, &w));

  PoolParams p;
  p.planes = xs[0] * xs[1];
  p.in_h = xs[2];
  p.in_w = xs[3];
  p.out_h = w.out[0];
  p.out_w = w.out[1];
  p.kernel_h = w.kernel[0];
  p.kernel_w = w.kernel[1];
  p.stride_h = w.stride[0];
  p.stride_w = w.stride[1];
  p.dilation_h = w.dilation[0];
  p.dilation_w = w.dilation[1];
  p.pad_top = w.pad_begin[0];
  p.pad_left = w.pad_begin[1];
  p.pad_bottom = w.pad_end[0];
  p.pad_right = w.pad_end[1];
  if (!is_max) {
    const int64_t cip = v.node.attr_int("count_include_pad", 0);
    if (cip != 0 && cip != 1)
      return InvalidModel(cat(v.where(), "attribute 'count_include_pad' = ", cip, " must be 0 or 1"));
    p.count_include_pad = cip == 1;
  }
  return p;
}

Shape pool_output_shape(const NodeView& v, const PoolParams& p) {
  const Shape& xs = v.input(0)->shape;
  return Shape{xs[0], xs[1], p.out_h, p.out_w};
}

// Kernel name: "maxpool_f32_ref" / "maxpool_f32__avx512" ...
std::string kernel_name(const char* op, const VecOps* vec) {
  return vec ? std::string(op) + "_f32__" + vec->isa : std::string(op) + "_f32_ref";
}

// vec == nullptr (kScalar) runs the reference kernels.
class PoolKernel final : public Kernel {
 public:
  PoolKernel(const PoolParams& p, bool is_max, const VecOps* vec)
      : p_(p), is_max_(is_max), vec_(vec), name_(kernel_name(is_max ? "maxpool" : "avgpool", vec)) {}
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    float* y = a.outputs[0].as<float>();
    if (vec_ != nullptr) {
      if (is_max_)
        maxpool2d_f32_vec(*vec_, p_, x, y, a.pool);
      else
        avgpool2d_f32_vec(*vec_, p_, x, y, a.pool);
    } else if (is_max_) {
      maxpool2d_f32_ref(p_, x, y, a.pool);
    } else {
      avgpool2d_f32_ref(p_, x, y, a.pool);
    }
    return {};
  }

 private:
  PoolParams p_;
  bool is_max_;
  const VecOps* vec_;
  std::string name_;
};

// uint8 MaxPool: the separable kernel, or the reference for kScalar.
class MaxPoolU8Kernel final : public Kernel {
 public:
  MaxPoolU8Kernel(const PoolParams& p, bool ref, int threads) : p_(p), ref_(ref), threads_(std::max(1, threads)) {}
  const char* name() const override { return ref_ ? "maxpool_u8_ref" : "maxpool_u8"; }
  size_t scratch_bytes() const override { return ref_ ? 0 : qmaxpool2d_scratch_bytes(p_, threads_); }
  Status run(const KernelArgs& a) override {
    const auto* x = a.inputs[0].as<const uint8_t>();
    auto* y = a.outputs[0].as<uint8_t>();
    if (ref_)
      maxpool2d_u8_ref(p_, x, y, a.pool);
    else
      qmaxpool2d_u8(p_, x, y, a.scratch, threads_, a.pool);
    return {};
  }

 private:
  PoolParams p_;
  bool ref_;
  int threads_;
};

Status pool_infer(const NodeView& v, bool is_max) {
  SYNET_ASSIGN_OR_RETURN(PoolParams p, parse_pool(v, is_max));
  set_output(v, 0, v.input(0)->dtype == DType::kUint8 ? DType::kUint8 : DType::kFloat32, pool_output_shape(v, p));
  return {};
}

Expected<std::unique_ptr<Kernel>> pool_create(const NodeView& v, bool is_max, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(PoolParams p, parse_pool(v, is_max));
  if (v.input(0)->dtype == DType::kUint8)
    return make_kernel<MaxPoolU8Kernel>(p, config.isa == IsaLevel::kScalar, config.num_threads);
  return make_kernel<PoolKernel>(p, is_max, vec_ops(config.isa));
}

uint64_t pool_macs(const NodeView& v) {
  const Attribute* ks = v.node.find_attr("kernel_shape");
  if (ks == nullptr || ks->ints.size() != 2) return 0;
  return mul_macs({static_cast<int64_t>(output_numel_macs(v)), ks->ints[0], ks->ints[1]});
}

class GlobalAvgPoolKernel final : public Kernel {
 public:
  GlobalAvgPoolKernel(int64_t outer, int64_t inner, const VecOps* vec)
      : outer_(outer), inner_(inner), vec_(vec), name_(kernel_name("global_avgpool", vec)) {}
  const char* name() const override { return name_.c_str(); }
  Status run(const KernelArgs& a) override {
    if (vec_ != nullptr)
      global_avgpool_f32_vec(*vec_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), outer_, inner_, a.pool);
    else
      global_avgpool_f32_ref(a.inputs[0].as<const float>(), a.outputs[0].as<float>(), outer_, inner_, a.pool);
    return {};
  }

 private:
  int64_t outer_, inner_;
  const VecOps* vec_;
  std::string name_;
};

Status check_global(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 1, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
  return check_rank(v, 0, "X", 3, kMaxRank);
}

}  // namespace

Status maxpool_infer(const NodeView& v) { return pool_infer(v, true); }
Status avgpool_infer(const NodeView& v) { return pool_infer(v, false); }
Expected<std::unique_ptr<Kernel>> maxpool_create(const NodeView& v, const KernelConfig& config) {
  return pool_create(v, true, config);
}
Expected<std::unique_ptr<Kernel>> avgpool_create(const NodeView& v, const KernelConfig& config) {
  return pool_create(v, false, config);
}
uint64_t maxpool_macs(const NodeView& v) { return pool_macs(v); }
uint64_t avgpool_macs(const NodeView& v) { return pool_macs(v); }

Status global_avgpool_infer(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_global(v));
  Shape y = v.input(0)->shape;
  for (int d = 2; d < y.rank; ++d) y[d] = 1;
  set_output(v, 0, DType::kFloat32, y);
  return {};
}

Expected<std::unique_ptr<Kernel>> global_avgpool_create(const NodeView& v, const KernelConfig& config) {
  SYNET_RETURN_IF_ERROR(check_global(v));
  const Shape& x = v.input(0)->shape;
  const int64_t outer = x[0] * x[1];
  return make_kernel<GlobalAvgPoolKernel>(outer, outer > 0 ? x.numel() / outer : 0, vec_ops(config.isa));
}

uint64_t global_avgpool_macs(const NodeView& v) {
  const TensorInfo* x = v.input(0);
  return x ? mul_macs({x->shape.numel()}) : 0;
}

}  // namespace synet::compute
