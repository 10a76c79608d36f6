// QConv (SyNeT): INT8 convolution with the requantisation of
// kernels/ref/qgemm_ref.h fused into the GEMM epilogue.
//   inputs:  0 X uint8 NCHW; 1 W int8 [M, C/group, kH, kW] (constant);
//            2 scale float [M] (constant): w_scale[m] * x_scale / y_scale for a
//              uint8 output, w_scale[m] * x_scale for a float output;
//            3 B float [M] (optional constant): fp32 bias / y_scale (uint8
//              output) or the fp32 bias (float output);
//            4 residual uint8 (optional; the output's shape; uint8 output only)
//   attributes: the Conv window attributes; x_zero_point; output = "uint8"
//            (default) with y_zero_point, y_min, y_max (ReLU: y_min =
//            y_zero_point), residual_zero_point, residual_scale (its scale /
//            y_scale); or output = "float32" with relu (0/1): the edge of an
//            FP32 island, dequantised in the epilogue.
// The calibration tool writes these nodes; kernels/common/qconv.h runs them.
#include <cmath>
#include <string>
#include <vector>

#include "common/qconv.h"
#include "ops/compute/compute_common.h"
#include "ops/compute/compute_defs.h"
#include "ops/compute/spatial.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

struct QConvSpec {
  ConvParams p;
  int32_t x_zp = 0;
  bool float_out = false;
  QgemmEpilogue ep;  // without pointers
};

Status check_range(const NodeView& v, const char* attr, int64_t value, int64_t lo, int64_t hi) {
  if (value < lo || value > hi)
    return InvalidModel(cat(v.where(), "attribute '", attr, "' = ", value, " must be in [", lo, ", ", hi, "]"));
  return {};
}

Expected<QConvSpec> parse_qconv(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 5, 1, 1));
  SYNET_RETURN_IF_ERROR(check_attrs(v, {{"auto_pad", AttrType::kString},
                                        {"dilations", AttrType::kInts},
                                        {"group", AttrType::kInt},
                                        {"kernel_shape", AttrType::kInts},
                                        {"pads", AttrType::kInts},
                                        {"strides", AttrType::kInts},
                                        {"x_zero_point", AttrType::kInt},
                                        {"output", AttrType::kString},
                                        {"y_zero_point", AttrType::kInt},
                                        {"y_min", AttrType::kInt},
                                        {"y_max", AttrType::kInt},
                                        {"residual_zero_point", AttrType::kInt},
                                        {"residual_scale", AttrType::kFloat},
                                        {"relu", AttrType::kInt}}));
  SYNET_RETURN_IF_ERROR(require_input(v, 0, "X", DType::kUint8));
  SYNET_RETURN_IF_ERROR(require_input(v, 1, "W", DType::kInt8));
  SYNET_RETURN_IF_ERROR(require_float(v, 2, "scale"));
  SYNET_RETURN_IF_ERROR(optional_float(v, 3, "B"));
  SYNET_RETURN_IF_ERROR(optional_input(v, 4, "residual", DType::kUint8));
  QConvSpec s;
  SYNET_ASSIGN_OR_RETURN(s.p, parse_conv_geometry(v));
  const ConvParams& p = s.p;
  for (size_t i : {size_t{1}, size_t{2}, size_t{3}}) {
    const TensorInfo* t = v.input(i);
    if (t != nullptr && (!t->is_constant() || t->data == nullptr))
      return Unsupported(cat(v.where(), "input ", i, " '", t->name, "' must be a constant (packed at load time)"));
  }
  for (size_t i : {size_t{2}, size_t{3}}) {
    const TensorInfo* t = v.input(i);
    if (t != nullptr && (t->shape.rank != 1 || t->shape[0] != p.out_c))
      return InvalidModel(cat(v.where(), "input ", i, " '", t->name, "' has shape ", t->shape.to_string(),
                              "; expected [", p.out_c, "]"));
  }
  const float* scale = v.input(2)->as<float>();
  for (int64_t m = 0; m < p.out_c; ++m)
    if (!std::isfinite(scale[m]))
      return InvalidModel(cat(v.where(), "scale[", m, "] = ", scale[m], " is not finite"));
  s.x_zp = static_cast<int32_t>(v.node.attr_int("x_zero_point", 0));
  SYNET_RETURN_IF_ERROR(check_range(v, "x_zero_point", s.x_zp, 0, 255));
  const std::string out = v.node.attr_string("output", "uint8");
  if (out != "uint8" && out != "float32")
    return InvalidModel(cat(v.where(), "attribute 'output' = '", out, "' must be 'uint8' or 'float32'"));
  s.float_out = out == "float32";
  QgemmEpilogue& ep = s.ep;
  ep.out = s.float_out ? QOutType::kF32 : QOutType::kU8;
  ep.relu = v.node.attr_int("relu", 0) != 0;
  ep.out_zp = static_cast<int32_t>(v.node.attr_int("y_zero_point", 0));
  ep.out_min = static_cast<int32_t>(v.node.attr_int("y_min", 0));
  ep.out_max = static_cast<int32_t>(v.node.attr_int("y_max", 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_zero_point", ep.out_zp, 0, 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_min", ep.out_min, 0, 255));
  SYNET_RETURN_IF_ERROR(check_range(v, "y_max", ep.out_max, ep.out_min, 255));
  if (v.input(4) != nullptr) {
    if (s.float_out) return Unsupported(cat(v.where(), "a residual needs output = 'uint8'"));
    const Shape ys{p.batch, p.out_c, p.out_h, p.out_w};
    if (v.input(4)->shape != ys)
      return InvalidModel(cat(v.where(), "residual '", v.input(4)->name, "' has shape ", v.input(4)->shape.to_string(),
                              "; it must equal the output shape ", ys.to_string()));
    ep.res_zp = static_cast<int32_t>(v.node.attr_int("residual_zero_point", 0));
    ep.res_scale = v.node.attr_float("residual_scale", 0.f);
    SYNET_RETURN_IF_ERROR(check_range(v, "residual_zero_point", ep.res_zp, 0, 255));
    if (!std::isfinite(ep.res_scale))
      return InvalidModel(cat(v.where(), "attribute 'residual_scale' = ", ep.res_scale, " is not finite"));
  }
  return s;
}

class QConvKernel final : public Kernel {
 public:
  QConvKernel(QConvSpec s, QConv conv) : s_(std::move(s)), conv_(std::move(conv)), name_(conv_.name()) {}
  const char* name() const override { return name_.c_str(); }
  size_t scratch_bytes() const override { return conv_.scratch_bytes(); }
  Status run(const KernelArgs& a) override {
    QgemmEpilogue ep = s_.ep;
    ep.c = a.outputs[0].data;
    ep.ldc = s_.p.out_h * s_.p.out_w;
    ep.scale = a.inputs[2].as<const float>();
    ep.bias = a.inputs.size() > 3 && a.inputs[3].present() ? a.inputs[3].as<const float>() : nullptr;
    if (a.inputs.size() > 4 && a.inputs[4].present()) {
      ep.residual = a.inputs[4].as<const uint8_t>();
      ep.ld_residual = ep.ldc;
    }
    qconv_run(conv_, a.inputs[0].as<const uint8_t>(), ep, a.scratch, a.pool);
    return {};
  }

 private:
  QConvSpec s_;
  QConv conv_;
  std::string name_;
};

}  // namespace

Status qconv_infer(const NodeView& v) {
  SYNET_ASSIGN_OR_RETURN(QConvSpec s, parse_qconv(v));
  set_output(v, 0, s.float_out ? DType::kFloat32 : DType::kUint8, Shape{s.p.batch, s.p.out_c, s.p.out_h, s.p.out_w});
  return {};
}

Expected<std::unique_ptr<Kernel>> qconv_create(const NodeView& v, const KernelConfig& config) {
  SYNET_ASSIGN_OR_RETURN(QConvSpec s, parse_qconv(v));
  QConv conv;
  SYNET_RETURN_IF_ERROR(
      synet::qconv_create(s.p, v.input(1)->as<int8_t>(), s.x_zp, config.isa, config.cpu, config.num_threads, &conv)
          .with_context(v.where()));
  return make_kernel<QConvKernel>(std::move(s), std::move(conv));
}

uint64_t qconv_macs(const NodeView& v) { return conv_macs(v); }

}  // namespace synet::compute
