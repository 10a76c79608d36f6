// ResizeConv (SyNeT): Y = Conv(Resize(X), W) + residual, with no bias and no
// activation; the importer writes it for the pooled branches of a PSP head
// (models/onnx_import/pass_fuse_resize_conv.cpp), chained through `residual`
// into the Conv over the trunk features.
//   inputs:  0 X float [N, C, h, w]; 1 W float [O, C, kH, kW] (constant for
//            the factorised kernel); 2 residual float (optional; Y's shape)
//   attributes: the Resize's mode / coordinate_transformation_mode /
//            nearest_mode; resize_shape [H, W] (the resized size) and
//            resize_scales [sH, sW] (the scales its coordinates use); the
//            Conv's kernel_shape / pads / strides / dilations over the
//            resized map (group 1, explicit pads).
// The INT8 form (`synet calibrate`): X uint8 with attribute x_zero_point, W
// int8 (constant), input 3 scale float [O] (constant) = w_scale[o] · x_scale;
// the output stays float (the GEMM's int32 sums are scaled, then sampled).
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "common/resize_conv.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/resize_modes.h"
#include "ops/compute/spatial.h"
#include "ref/resize_conv_ref.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

struct ResizeConvSpec {
  ResizeConvParams p;
  bool int8 = false;
  int32_t x_zp = 0;
  ResizeCoord coord = ResizeCoord::kHalfPixel;
  ResizeNearest nearest = ResizeNearest::kRoundPreferFloor;
  float scale_h = 1.f, scale_w = 1.f;
};

Expected<ResizeConvSpec> parse_resize_conv(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 2, 4, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"mode", AttrType::kString},
                                        {"coordinate_transformation_mode", AttrType::kString},
                                        {"nearest_mode", AttrType::kString},
                                        {"resize_shape", AttrType::kInts},
                                        {"resize_scales", AttrType::kFloats},
                                        {"kernel_shape", AttrType::kInts},
                                        {"pads", AttrType::kInts},
                                        {"strides", AttrType::kInts},
                                        {"dilations", AttrType::kInts},
                                        {"x_zero_point", AttrType::kInt}}));
  ResizeConvSpec s;
  s.int8 = v.input(0) != nullptr && v.input(0)->dtype == DType::kUint8;
  if (s.int8) {
    SYNET_RETURN_IF_ERROR(require_input(v, 0, "X", DType::kUint8));
    SYNET_RETURN_IF_ERROR(require_input(v, 1, "W", DType::kInt8));
    SYNET_RETURN_IF_ERROR(require_float(v, 3, "scale"));
    const int64_t zp = v.node.attr_int("x_zero_point", 0);
    if (zp < 0 || zp > 255)
      return InvalidModel(cat(v.where(), "attribute 'x_zero_point' = ", zp, " must be in [0, 255]"));
    s.x_zp = static_cast<int32_t>(zp);
    if (!v.input(1)->is_constant() || !v.input(3)->is_constant())
      return InvalidModel(cat(v.where(), "the INT8 form needs constant W and scale"));
  } else {
    SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
    SYNET_RETURN_IF_ERROR(require_float(v, 1, "W"));
    if (v.input(3) != nullptr)
      return InvalidModel(cat(v.where(), "input 3 (scale) belongs to the INT8 form (uint8 X)"));
  }
  SYNET_RETURN_IF_ERROR(optional_float(v, 2, "residual"));
  ResizeConvParams& p = s.p;
  SYNET_RETURN_IF_ERROR(parse_resize_modes(v, &p.mode, &s.coord, &s.nearest));
  const Shape& xs = v.input(0)->shape;
  const Shape& ws = v.input(1)->shape;
  if (xs.rank != 4) return Unsupported(cat(v.where(), "input X has shape ", xs.to_string(), "; expected NCHW"));
  if (ws.rank != 4 || ws[1] != xs[1])
    return InvalidModel(cat(v.where(), "weight W has shape ", ws.to_string(), "; expected [O, ", xs[1], ", kH, kW]"));
  if (xs[2] < 1 || xs[3] < 1)
    return InvalidModel(cat(v.where(), "input X has shape ", xs.to_string(), "; cannot resize an empty map"));
  const std::vector<int64_t> size = v.node.attr_ints("resize_shape");
  if (size.size() != 2 || size[0] < 1 || size[1] < 1 || size[0] > kMaxElems || size[1] > kMaxElems)
    return InvalidModel(cat(v.where(), "attribute 'resize_shape' must be 2 positive sizes [H, W]"));
  const std::vector<float> scales = v.node.attr_floats("resize_scales");
  if (scales.size() != 2 || !(scales[0] > 0.f) || !(scales[1] > 0.f) || std::isinf(scales[0]) || std::isinf(scales[1]))
    return InvalidModel(cat(v.where(), "attribute 'resize_scales' must be 2 positive finite scales [sH, sW]"));
  s.scale_h = scales[0];
  s.scale_w = scales[1];
  p.in_h = xs[2];
  p.in_w = xs[3];
  ConvParams& c = p.conv;
  c.batch = xs[0];
  c.in_c = xs[1];
  c.in_h = size[0];
  c.in_w = size[1];
  c.out_c = ws[0];
  const int64_t kernel[2] = {ws[2], ws[3]};
  if (const Attribute* ks = v.node.find_attr("kernel_shape")) {
    if (ks->ints.size() != 2 || ks->ints[0] != kernel[0] || ks->ints[1] != kernel[1])
      return InvalidModel(cat(v.where(), "attribute 'kernel_shape' does not match weight W's shape ", ws.to_string()));
  }
  Window2D win;
  SYNET_RETURN_IF_ERROR(resolve_window(v, c.in_h, c.in_w, kernel, WindowOptions{}, &win));
  c.kernel_h = win.kernel[0];
  c.kernel_w = win.kernel[1];
  c.stride_h = win.stride[0];
  c.stride_w = win.stride[1];
  c.dilation_h = win.dilation[0];
  c.dilation_w = win.dilation[1];
  c.pad_top = win.pad_begin[0];
  c.pad_left = win.pad_begin[1];
  c.out_h = win.out[0];
  c.out_w = win.out[1];
  const Shape ys{c.batch, c.out_c, c.out_h, c.out_w};
  SYNET_RETURN_IF_ERROR(check_shape(v, ys, "output Y"));
  if (const TensorInfo* r = v.input(2); r != nullptr && r->shape != ys)
    return InvalidModel(cat(v.where(), "input 2 (residual) '", r->name, "' has shape ", r->shape.to_string(),
                            "; it must equal the output shape ", ys.to_string()));
  if (const TensorInfo* sc = v.input(3); sc != nullptr && (sc->shape.rank != 1 || sc->shape[0] != c.out_c))
    return InvalidModel(cat(v.where(), "input 3 (scale) has shape ", sc->shape.to_string(), "; expected [", c.out_c,
                            "]"));
  return s;
}

// The tables both kernels sample with, built as Resize builds its own.
struct ResizeTables {
  ResizeAxisTable rows, cols;
  ResizeTables(const ResizeConvSpec& s)
      : rows(make_resize_axis(s.p.mode, s.coord, s.nearest, s.p.in_h, s.p.conv.in_h, s.scale_h)),
        cols(make_resize_axis(s.p.mode, s.coord, s.nearest, s.p.in_w, s.p.conv.in_w, s.scale_w)) {}
};

const float* residual_of(const KernelArgs& a) {
  return a.inputs.size() > 2 && a.inputs[2].present() ? a.inputs[2].as<const float>() : nullptr;
}

class ResizeConvRefKernel final : public Kernel {
 public:
  explicit ResizeConvRefKernel(const ResizeConvSpec& s) : tables_(s), p_(s.p) {
    p_.rows = &tables_.rows;
    p_.cols = &tables_.cols;
  }
  ResizeConvRefKernel(const ResizeConvRefKernel&) = delete;
  ResizeConvRefKernel& operator=(const ResizeConvRefKernel&) = delete;
  const char* name() const override { return "resize_conv_f32_ref"; }
  size_t scratch_bytes() const override { return resize_conv_ref_scratch_floats(p_) * sizeof(float); }
  Status run(const KernelArgs& a) override {
    resize_conv_f32_ref(p_, a.inputs[0].as<const float>(), a.inputs[1].as<const float>(), residual_of(a),
                        a.outputs[0].as<float>(), static_cast<float*>(a.scratch), a.pool);
    return {};
  }

 private:
  ResizeTables tables_;
  ResizeConvParams p_;
};

// The INT8 form on the reference: (x - x_zero_point) and w · scale[o] as
// floats, then resize and convolve. The same products as the INT8 GEMM's,
// summed in float.
class ResizeConvU8RefKernel final : public Kernel {
 public:
  ResizeConvU8RefKernel(const ResizeConvSpec& s, const int8_t* w, const float* scale) : tables_(s), s_(s) {
    s_.p.rows = &tables_.rows;
    s_.p.cols = &tables_.cols;
    const ConvParams& c = s.p.conv;
    const int64_t per = c.in_c * c.kernel_h * c.kernel_w;
    w_.resize(static_cast<size_t>(c.out_c * per));
    for (int64_t o = 0; o < c.out_c; ++o)
      for (int64_t k = 0; k < per; ++k)
        w_[static_cast<size_t>(o * per + k)] = static_cast<float>(w[o * per + k]) * scale[o];
  }
  ResizeConvU8RefKernel(const ResizeConvU8RefKernel&) = delete;
  ResizeConvU8RefKernel& operator=(const ResizeConvU8RefKernel&) = delete;
  const char* name() const override { return "resize_conv_u8_ref"; }
  size_t scratch_bytes() const override {
    return (x_floats() + resize_conv_ref_scratch_floats(s_.p)) * sizeof(float);
  }
  Status run(const KernelArgs& a) override {
    auto* xf = static_cast<float*>(a.scratch);
    const uint8_t* x = a.inputs[0].as<const uint8_t>();
    for (size_t i = 0; i < x_floats(); ++i) xf[i] = static_cast<float>(static_cast<int32_t>(x[i]) - s_.x_zp);
    resize_conv_f32_ref(s_.p, xf, w_.data(), residual_of(a), a.outputs[0].as<float>(), xf + x_floats(), a.pool);
    return {};
  }

 private:
  size_t x_floats() const {
    return static_cast<size_t>(s_.p.conv.batch * s_.p.conv.in_c * s_.p.in_h * s_.p.in_w);
  }
  ResizeTables tables_;
  ResizeConvSpec s_;
  std::vector<float> w_;
};

class ResizeConvKernel final : public Kernel {
 public:
  ResizeConvKernel(ResizeConv rc, bool u8) : rc_(std::move(rc)), u8_(u8), name_(rc_.name()) {}
  const char* name() const override { return name_.c_str(); }
  size_t scratch_bytes() const override { return rc_.scratch_bytes(); }
  Status run(const KernelArgs& a) override {
    if (u8_) {
      rc_.run_u8(a.inputs[0].as<const uint8_t>(), residual_of(a), a.outputs[0].as<float>(), a.scratch, a.pool);
    } else {
      rc_.run(a.inputs[0].as<const float>(), residual_of(a), a.outputs[0].as<float>(), a.scratch, a.pool);
    }
    return {};
  }

 private:
  ResizeConv rc_;
  bool u8_;
  std::string name_;
};

}  // namespace

Status resize_conv_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(ResizeConvSpec s, parse_resize_conv(v));
  const ConvParams& c = s.p.conv;
  set_output(v, 0, DType::kFloat32, Shape{c.batch, c.out_c, c.out_h, c.out_w});
  return {};
}

Expected<std::unique_ptr<Kernel>> resize_conv_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(ResizeConvSpec s, parse_resize_conv(v));
  const TensorInfo* w = v.input(1);
  const bool too_wide = s.p.conv.kernel_h > ResizeConv::kMaxKernel || s.p.conv.kernel_w > ResizeConv::kMaxKernel;
  if (s.int8) {
    const float* scale = v.input(3)->as<float>();
    if (config.isa == IsaLevel::kScalar || too_wide)
      return make_kernel<ResizeConvU8RefKernel>(s, w->as<int8_t>(), scale);
    ResizeTables t(s);
    ResizeConvParams p = s.p;
    p.rows = &t.rows;
    p.cols = &t.cols;
    return make_kernel<ResizeConvKernel>(
        ResizeConv(p, w->as<int8_t>(), scale, s.x_zp, config.isa, config.cpu, config.num_threads), true);
  }
  // The factorised kernel packs W at load; kScalar and a W computed at run
  // time take the reference (resize, then convolve), as do kernels wider than
  // the fast one's fixed term arrays.
  if (config.isa == IsaLevel::kScalar || !w->is_constant() || w->data == nullptr || too_wide)
    return make_kernel<ResizeConvRefKernel>(s);
  ResizeTables t(s);
  ResizeConvParams p = s.p;
  p.rows = &t.rows;
  p.cols = &t.cols;
  return make_kernel<ResizeConvKernel>(ResizeConv(p, w->as<float>(), config.isa, config.cpu, config.num_threads),
                                       false);
}

// What the factorised kernel multiplies: the GEMM on the small map plus the
// two sampling passes (at most two source samples per tap and axis).
uint64_t resize_conv_macs(const NodeView& v) {
  const TensorInfo* x = v.input(0);
  const TensorInfo* w = v.input(1);
  if (x == nullptr || w == nullptr || x->shape.rank != 4 || w->shape.rank != 4 || v.outputs.empty() ||
      v.outputs[0] == nullptr || v.outputs[0]->shape.rank != 4)
    return 0;
  const Shape& xs = x->shape;
  const Shape& ws = w->shape;
  const Shape& ys = v.outputs[0]->shape;
  const uint64_t gemm = mul_macs({xs[0], xs[2], xs[3], ws[0], ws[1], ws[2], ws[3]});
  const uint64_t cols = mul_macs({xs[0], xs[2], ws[2], ys[3], ws[3], 2, ws[0]});
  const uint64_t rows = mul_macs({ys[0], ys[2], ws[2], 2, ys[3], ws[0]});
  return gemm + cols + rows;
}

}  // namespace synet::compute
