// Conv (ONNX, 2-D only) with SyNeT's fused epilogue: optional 4th input
// `residual` and attribute `activation`.
#include <cmath>
#include <limits>
#include <string>
#include <utility>

#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/spatial.h"
#include "ops/compute/conv_fast.h"
#include "ref/conv_ref.h"
#include "str_cat.h"

namespace synet::compute {

Expected<ConvParams> parse_conv_geometry(const NodeView& v) {
  const Shape& xs = v.input(0)->shape;
  const Shape& ws = v.input(1)->shape;
  if (xs.rank != 4)
    return Unsupported(cat(v.where(), "input X has shape ", xs.to_string(),
                           "; only 2-D convolution (rank-4 NCHW input) is supported"));
  if (ws.rank != 4)
    return InvalidModel(cat(v.where(), "weight W has shape ", ws.to_string(), "; expected rank 4 [M, C/group, kH, kW]"));

  ConvParams p;
  p.batch = xs[0];
  p.in_c = xs[1];
  p.in_h = xs[2];
  p.in_w = xs[3];
  p.out_c = ws[0];
  p.group = v.node.attr_int("group", 1);
  if (p.group < 1 || p.group > kMaxElems)
    return InvalidModel(cat(v.where(), "attribute 'group' = ", p.group, " must be >= 1"));
  if (p.in_c % p.group != 0)
    return InvalidModel(cat(v.where(), "attribute 'group' = ", p.group, " does not divide the input channels ",
                            p.in_c));
  if (p.out_c % p.group != 0)
    return InvalidModel(cat(v.where(), "attribute 'group' = ", p.group, " does not divide the output channels ",
                            p.out_c, " (W shape ", ws.to_string(), ")"));
  if (ws[1] != p.in_c / p.group)
    return InvalidModel(cat(v.where(), "weight W has shape ", ws.to_string(), " but input has ", p.in_c,
                            " channels and group = ", p.group, ": W's dim 1 must be ", p.in_c / p.group));

  const int64_t kernel[2] = {ws[2], ws[3]};
  if (const Attribute* ks = v.node.find_attr("kernel_shape")) {
    if (ks->ints.size() != 2 || ks->ints[0] != kernel[0] || ks->ints[1] != kernel[1])
      return InvalidModel(cat(v.where(), "attribute 'kernel_shape' does not match weight W's shape ",
                              ws.to_string()));
  }
  Window2D win;
  SYNET_RETURN_IF_ERROR(resolve_window(v, p.in_h, p.in_w, kernel, WindowOptions{}, &win));
  p.kernel_h = win.kernel[0];
  p.kernel_w = win.kernel[1];
  p.stride_h = win.stride[0];
  p.stride_w = win.stride[1];
  p.dilation_h = win.dilation[0];
  p.dilation_w = win.dilation[1];
  p.pad_top = win.pad_begin[0];
  p.pad_left = win.pad_begin[1];
  p.out_h = win.out[0];
  p.out_w = win.out[1];
  SYNET_RETURN_IF_ERROR(check_shape(v, Shape{p.batch, p.out_c, p.out_h, p.out_w}, "output Y"));

  return p;
}

namespace {

Expected<ConvParams> parse_conv(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 4, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"auto_pad", AttrType::kString},
                                        {"dilations", AttrType::kInts},
                                        {"group", AttrType::kInt},
                                        {"kernel_shape", AttrType::kInts},
                                        {"pads", AttrType::kInts},
                                        {"strides", AttrType::kInts},
                                        {"activation", AttrType::kString},
                                        {"clip_min", AttrType::kFloat},
                                        {"clip_max", AttrType::kFloat}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
  SYNET_RETURN_IF_ERROR(require_float(v, 1, "W"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 2, "B"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 3, "residual"));
  SYNET_ASSIGN_OR_RETURN(ConvParams p, parse_conv_geometry(v));
  if (const TensorInfo* b = v.input(2)) {
    if (b->shape.rank != 1 || b->shape[0] != p.out_c)
      return InvalidModel(cat(v.where(), "bias B has shape ", b->shape.to_string(), "; expected [", p.out_c, "]"));
  }
  if (const TensorInfo* r = v.input(3)) {
    const Shape ys{p.batch, p.out_c, p.out_h, p.out_w};
    if (r->shape != ys)
      return InvalidModel(cat(v.where(), "input 3 (residual) '", r->name, "' has shape ", r->shape.to_string(),
                              "; it must equal the output shape ", ys.to_string()));
  }

  const std::string act = v.node.attr_string("activation", "");
  if (act.empty()) {
    p.activation = ConvActivation::kNone;
  } else if (act == "relu") {
    p.activation = ConvActivation::kRelu;
  } else if (act == "hardswish") {
    p.activation = ConvActivation::kHardSwish;
  } else if (act == "clip") {
    p.activation = ConvActivation::kClip;
    p.clip_min = v.node.attr_float("clip_min", -std::numeric_limits<float>::infinity());
    p.clip_max = v.node.attr_float("clip_max", std::numeric_limits<float>::infinity());
    if (std::isnan(p.clip_min) || std::isnan(p.clip_max) || p.clip_min > p.clip_max)
      return InvalidModel(cat(v.where(), "attributes 'clip_min' = ", p.clip_min, " and 'clip_max' = ", p.clip_max,
                              " must satisfy clip_min <= clip_max"));
  } else {
    return Unsupported(cat(v.where(), "attribute 'activation' = '", act,
                           "' is not supported (expected '', 'relu', 'clip' or 'hardswish')"));
  }
  return p;
}

class ConvKernel final : public Kernel {
 public:
  explicit ConvKernel(const ConvParams& p) : p_(p) {}
  const char* name() const override { return "conv_f32_ref"; }
  Status run(const KernelArgs& a) override {
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    conv2d_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), bias, residual,
                   a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  ConvParams p_;
};

}  // namespace

Status conv_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(ConvParams p, parse_conv(v));
  set_output(v, 0, DType::kFloat32, Shape{p.batch, p.out_c, p.out_h, p.out_w});
  return {};
}

Expected<std::unique_ptr<Kernel>> conv_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(ConvParams p, parse_conv(v));
  const TensorInfo* w = v.input(1);
  const bool const_w = w->is_constant() && w->data != nullptr;
  ConvAlgorithm algo = choose_conv_algorithm(p, config.isa);
  // Packing needs the weights at load time; a weight computed at run time
  // (rare: only from unfolded graphs) keeps the reference kernel.
  if (algo != ConvAlgorithm::kDepthwise && !const_w) algo = ConvAlgorithm::kReference;
  switch (algo) {
    case ConvAlgorithm::kPointwiseGemm: return make_conv_pointwise_gemm(p, w->as<float>(), config);
    case ConvAlgorithm::kImplicitGemm: return make_conv_implicit_gemm(p, w->as<float>(), config);
    case ConvAlgorithm::kPixelMajorGemm: return make_conv_pixel_major_gemm(p, w->as<float>(), config);
    case ConvAlgorithm::kWinograd: return make_conv_winograd(p, w->as<float>(), config);
    case ConvAlgorithm::kWinogradPixelMajor: return make_conv_winograd_pixel_major(p, w->as<float>(), config);
    case ConvAlgorithm::kDepthwise: return make_conv_depthwise(p, nullptr, config);
    case ConvAlgorithm::kStem: return make_conv_stem(p, w->as<float>(), config);
    case ConvAlgorithm::kReference: break;
  }
  return make_kernel<ConvKernel>(p);
}

uint64_t conv_macs(const NodeView& v) {
  const TensorInfo* w = v.input(1);
  if (w == nullptr || w->shape.rank != 4 || v.outputs.empty() || v.outputs[0] == nullptr) return 0;
  const Shape& y = v.outputs[0]->shape;
  if (y.rank != 4) return 0;
  // W's dim 1 is already C/group.
  return mul_macs({y[0], y[1], y[2], y[3], w->shape[1], w->shape[2], w->shape[3]});
}

}  // namespace synet::compute
