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
#include "ops/compute/qepilogue_spec.h"
#include "ops/compute/spatial.h"
#include "str_cat.h"

namespace synet::compute {

namespace {

struct QConvSpec : QEpilogueSpec {
  ConvParams p;
};

Expected<QConvSpec> parse_qconv(const NodeView& v) {
  SYNET_RETURN_IF_ERROR(check_arity(v, 3, 5, 1, 1));
  SYNET_RETURN_IF_ERROR(check_quant_attrs(v, /*conv_window=*/true));
  SYNET_RETURN_IF_ERROR(check_quant_inputs(v));
  QConvSpec s;
  SYNET_ASSIGN_OR_RETURN(s.p, parse_conv_geometry(v));
  const ConvParams& p = s.p;
  SYNET_ASSIGN_OR_RETURN(static_cast<QEpilogueSpec&>(s),
                         parse_requant(v, p.out_c, Shape{p.batch, p.out_c, p.out_h, p.out_w}));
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
