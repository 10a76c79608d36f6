// Resize (opsets 11-17): 4-D input, resize of H and W only, constant
// scales or sizes; nearest and bilinear.
#include <cmath>
#include <string>

#include "common/vecops_run.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/resize_modes.h"
#include "ref/resize_ref.h"
#include "str_cat.h"

namespace synet::compute {

Status parse_resize_modes(const NodeView& v, ResizeMode* mode_out, ResizeCoord* coord_out, ResizeNearest* nearest_out) {
  const std::string mode = v.node.attr_string("mode", "nearest");
  if (mode == "nearest") {
    *mode_out = ResizeMode::kNearest;
  } else if (mode == "linear") {
    *mode_out = ResizeMode::kLinear;
  } else if (mode == "cubic") {
    return Unsupported(cat(v.where(), "attribute 'mode' = 'cubic' is not supported (use 'nearest' or 'linear')"));
  } else {
    return InvalidModel(cat(v.where(), "attribute 'mode' = '", mode, "' is not one of nearest, linear, cubic"));
  }
  const std::string coord = v.node.attr_string("coordinate_transformation_mode", "half_pixel");
  if (coord == "half_pixel") {
    *coord_out = ResizeCoord::kHalfPixel;
  } else if (coord == "pytorch_half_pixel") {
    *coord_out = ResizeCoord::kPytorchHalfPixel;
  } else if (coord == "align_corners") {
    *coord_out = ResizeCoord::kAlignCorners;
  } else if (coord == "asymmetric") {
    *coord_out = ResizeCoord::kAsymmetric;
  } else if (coord == "tf_half_pixel_for_nn") {
    *coord_out = ResizeCoord::kTfHalfPixelForNn;
  } else if (coord == "tf_crop_and_resize") {
    return Unsupported(cat(v.where(),
                           "attribute 'coordinate_transformation_mode' = 'tf_crop_and_resize' is not "
                           "supported"));
  } else {
    return InvalidModel(cat(v.where(), "attribute 'coordinate_transformation_mode' = '", coord, "' is unknown"));
  }
  const std::string nearest = v.node.attr_string("nearest_mode", "round_prefer_floor");
  if (nearest == "round_prefer_floor") {
    *nearest_out = ResizeNearest::kRoundPreferFloor;
  } else if (nearest == "round_prefer_ceil") {
    *nearest_out = ResizeNearest::kRoundPreferCeil;
  } else if (nearest == "floor") {
    *nearest_out = ResizeNearest::kFloor;
  } else if (nearest == "ceil") {
    *nearest_out = ResizeNearest::kCeil;
  } else {
    return InvalidModel(cat(v.where(), "attribute 'nearest_mode' = '", nearest,
                            "' is not one of round_prefer_floor, round_prefer_ceil, floor, ceil"));
  }
  const int64_t antialias = v.node.attr_int("antialias", 0);
  if (antialias != 0) return Unsupported(cat(v.where(), "attribute 'antialias' = ", antialias, " is not supported"));
  return {};
}

namespace {

struct ResizeConfig {
  ResizeMode mode = ResizeMode::kNearest;
  ResizeCoord coord = ResizeCoord::kHalfPixel;
  ResizeNearest nearest = ResizeNearest::kRoundPreferFloor;
  int64_t out_h = 1, out_w = 1;
  float scale_h = 1.f, scale_w = 1.f;
};

bool has_elements(const TensorInfo* t) { return t != nullptr && t->shape.numel() > 0; }

Expected<ResizeConfig> parse_resize(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 1, 4, 1, 1));
  // cubic_coeff_a, exclude_outside and extrapolation_value only affect cubic
  // mode and tf_crop_and_resize, both rejected below, so they are accepted and unused.
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"mode", AttrType::kString},
                                        {"coordinate_transformation_mode", AttrType::kString},
                                        {"nearest_mode", AttrType::kString},
                                        {"cubic_coeff_a", AttrType::kFloat},
                                        {"exclude_outside", AttrType::kInt},
                                        {"extrapolation_value", AttrType::kFloat},
                                        {"antialias", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_float(v, 0, "X"));
  ResizeConfig c;
  SYNET_RETURN_IF_ERROR(parse_resize_modes(v, &c.mode, &c.coord, &c.nearest));
  const Shape& x = v.input(0)->shape;
  if (x.rank != 4)
    return Unsupported(
        cat(v.where(), "input X has shape ", x.to_string(), "; only 4-D NCHW input (resizing H and W) is supported"));
  const bool with_scales = has_elements(v.input(2)), with_sizes = has_elements(v.input(3));
  if (with_scales == with_sizes)
    return InvalidModel(cat(v.where(), "exactly one of 'scales' (input 2) and 'sizes' (input 3) must be non-empty"));
  if (with_scales) {
    SYNET_ASSIGN_OR_RETURN(std::vector<float> s, const_floats(v, 2, "scales"));
    if (s.size() != 4)
      return InvalidModel(cat(v.where(), "input 2 (scales) has ", s.size(), " values; expected 4 (one per axis)"));
    for (size_t i = 0; i < 4; ++i)
      if (!(s[i] > 0.f) || std::isinf(s[i]))
        return InvalidModel(cat(v.where(), "input 2 (scales) value ", s[i], " at axis ", i, " must be positive"));
    if (s[0] != 1.f || s[1] != 1.f)
      return Unsupported(cat(v.where(), "input 2 (scales) = [", s[0], ",", s[1], ",", s[2], ",", s[3],
                             "]: resizing the batch or channel axis is not supported"));
    c.scale_h = s[2];
    c.scale_w = s[3];
    // ONNX: output size is floor(input * scale); computed in double so large
    // scales cannot overflow an int64 conversion.
    const double oh = std::floor(static_cast<double>(x[2]) * s[2]);
    const double ow = std::floor(static_cast<double>(x[3]) * s[3]);
    if (oh > static_cast<double>(kMaxElems) || ow > static_cast<double>(kMaxElems))
      return InvalidModel(cat(v.where(), "input 2 (scales) gives an output that is too large"));
    c.out_h = static_cast<int64_t>(oh);
    c.out_w = static_cast<int64_t>(ow);
  } else {
    SYNET_ASSIGN_OR_RETURN(std::vector<int64_t> s, const_ints(v, 3, "sizes"));
    if (s.size() != 4)
      return InvalidModel(cat(v.where(), "input 3 (sizes) has ", s.size(), " values; expected 4 (one per axis)"));
    if (s[0] != x[0] || s[1] != x[1])
      return Unsupported(cat(v.where(), "input 3 (sizes) = [", s[0], ",", s[1], ",", s[2], ",", s[3],
                             "]: resizing the batch or channel axis is not supported (input ", x.to_string(), ")"));
    c.out_h = s[2];
    c.out_w = s[3];
    if (c.out_h < 1 || c.out_w < 1 || c.out_h > kMaxElems || c.out_w > kMaxElems)
      return InvalidModel(cat(v.where(), "input 3 (sizes) = [", s[0], ",", s[1], ",", s[2], ",", s[3],
                              "]: spatial sizes must be >= 1"));
    if (x[2] > 0 && x[3] > 0) {
      c.scale_h = static_cast<float>(c.out_h) / static_cast<float>(x[2]);
      c.scale_w = static_cast<float>(c.out_w) / static_cast<float>(x[3]);
    }
  }
  if (c.out_h < 1 || c.out_w < 1)
    return InvalidModel(
        cat(v.where(), "output spatial size ", c.out_h, "x", c.out_w, " is empty (input ", x.to_string(), ")"));
  if (x[2] < 1 || x[3] < 1)
    return InvalidModel(cat(v.where(), "input X has shape ", x.to_string(), "; cannot resize an empty image"));
  SYNET_RETURN_IF_ERROR(check_shape(v, Shape{x[0], x[1], c.out_h, c.out_w}, "output Y"));
  return c;
}

// vec == nullptr (kScalar) runs the reference kernel. The vector path gets
// int32 column tables and, for linear mode, per-thread scratch rows.
class ResizeKernel final : public Kernel {
 public:
  ResizeKernel(const ResizeConfig& c, const Shape& x, const VecOps* vec, int threads)
      : rows_(make_resize_axis(c.mode, c.coord, c.nearest, x[2], c.out_h, c.scale_h)),
        cols_(make_resize_axis(c.mode, c.coord, c.nearest, x[3], c.out_w, c.scale_w)),
        slots_(threads > 1 ? threads : 1) {
    p_.planes = x[0] * x[1];
    p_.in_h = x[2];
    p_.in_w = x[3];
    p_.out_h = c.out_h;
    p_.out_w = c.out_w;
    p_.mode = c.mode;
    p_.rows = &rows_;
    p_.cols = &cols_;
    if (vec != nullptr && make_resize_columns(cols_, x[3], &vcols_)) vec_ = vec;
    name_ = vec_ ? std::string("resize_f32__") + vec_->isa : "resize_f32_ref";
  }
  ResizeKernel(const ResizeKernel&) = delete;
  ResizeKernel& operator=(const ResizeKernel&) = delete;
  const char* name() const override { return name_.c_str(); }
  size_t scratch_bytes() const override {
    return vec_ ? static_cast<size_t>(slots_) * resize_slot_floats(p_) * sizeof(float) : 0;
  }
  Status run(const KernelArgs& a) override {
    if (vec_ != nullptr)
      resize2d_f32_vec(*vec_, p_, vcols_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(),
                       static_cast<float*>(a.scratch), slots_, a.pool);
    else
      resize2d_f32_ref(p_, a.inputs[0].as<const float>(), a.outputs[0].as<float>(), a.pool);
    return {};
  }

 private:
  ResizeAxisTable rows_, cols_;
  ResizeParams p_;
  int slots_;
  const VecOps* vec_ = nullptr;
  ResizeColumns vcols_;
  std::string name_;
};

}  // namespace

Status resize_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(ResizeConfig c, parse_resize(v));
  const Shape& x = v.input(0)->shape;
  set_output(v, 0, DType::kFloat32, Shape{x[0], x[1], c.out_h, c.out_w});
  return {};
}

Expected<std::unique_ptr<Kernel>> resize_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(ResizeConfig c, parse_resize(v));
  return make_kernel<ResizeKernel>(c, v.input(0)->shape, vec_ops(config.isa), config.num_threads);
}

uint64_t resize_macs(const NodeView& v) {
  return v.node.attr_string("mode", "nearest") == "linear" ? mul_macs({static_cast<int64_t>(output_numel_macs(v)), 3})
                                                           : 0;
}

}  // namespace synet::compute
