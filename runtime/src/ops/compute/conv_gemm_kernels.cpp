// Convolution as GEMM, per image and group: Y[oc, pixel] = W[oc, :] · B[:, pixel]
// with W packed once as the SGEMM A operand and bias / residual / activation
// fused into the micro-kernel's tile store.
//  - pointwise (1x1, stride 1, no padding): B is the input itself.
//  - implicit GEMM (any other kernel, stride, dilation, padding): B is
//    im2col(X), packed panel by panel straight from the image
//    (kernels/common/conv_im2col), so no im2col buffer exists.
#include <string>
#include <utility>
#include <vector>

#include "common/conv_im2col.h"
#include "common/sgemm.h"
#include "common/vecops.h"
#include "ops/compute/conv_fast.h"

namespace synet::compute {

namespace {

class ConvGemmKernel final : public Kernel {
 public:
  ConvGemmKernel(const ConvParams& p, bool implicit, const SgemmPlan& plan, AlignedFloats w, const VecOps* ops,
                 std::string name)
      : p_(p), implicit_(implicit), plan_(plan), w_(std::move(w)),
        copy_even_(ops != nullptr ? ops->copy_even : nullptr), name_(std::move(name)) {}
  size_t scratch_bytes() const override { return plan_.scratch_bytes(); }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    const int64_t in_plane = p_.in_h * p_.in_w, out_plane = p_.out_h * p_.out_w;
    const int64_t cin_g = p_.in_c / p_.group, cout_g = p_.out_c / p_.group;
    const size_t a_floats = plan_.packed_a_floats();
    for (int64_t b = 0; b < p_.batch; ++b) {
      for (int64_t g = 0; g < p_.group; ++g) {
        const float* xg = x + (b * p_.in_c + g * cin_g) * in_plane;
        const int64_t y_off = (b * p_.out_c + g * cout_g) * out_plane;
        SgemmEpilogue ep;
        ep.row_bias = bias != nullptr ? bias + g * cout_g : nullptr;
        ep.residual = residual != nullptr ? residual + y_off : nullptr;
        ep.ld_residual = out_plane;
        ep.act = p_.activation;
        ep.clip_min = p_.clip_min;
        ep.clip_max = p_.clip_max;
        const SgemmOperand wa{w_.data() + static_cast<size_t>(g) * a_floats, 0, false, true};
        SgemmOperand xb{xg, out_plane, false, false};
        Im2colSource src{&p_, xg, copy_even_};
        if (implicit_) {
          xb.pack_b = im2col_pack_panel;
          xb.pack_ctx = &src;
        }
        sgemm_run(plan_, wa, xb, y + y_off, out_plane, ep, a.scratch, a.pool);
      }
    }
    return {};
  }

 private:
  ConvParams p_;
  bool implicit_;
  SgemmPlan plan_;
  AlignedFloats w_;
  Im2colCopyEvenFn copy_even_ = nullptr;  // the kernel set's, for stride-2 packing
  std::string name_;
};

std::unique_ptr<Kernel> make_gemm(const ConvParams& p, const float* w, const KernelConfig& config, bool implicit) {
  const int64_t cin_g = p.in_c / p.group, cout_g = p.out_c / p.group;
  const int64_t k = cin_g * p.kernel_h * p.kernel_w;
  const SgemmPlan plan = sgemm_plan(config.isa, config.cpu, cout_g, p.out_h * p.out_w, k, config.num_threads);
  const size_t a_floats = plan.packed_a_floats();
  AlignedFloats packed(a_floats * static_cast<size_t>(p.group));
  // OIHW rows of one group are exactly that group's A matrix [cout_g][k].
  for (int64_t g = 0; g < p.group; ++g)
    sgemm_pack_a(plan, w + g * cout_g * k, k, false, packed.data() + static_cast<size_t>(g) * a_floats);
  std::string name = std::string(implicit ? "conv_f32_igemm__" : "conv_f32_1x1__") + plan.uk.name;
  return std::make_unique<ConvGemmKernel>(p, implicit, plan, std::move(packed), vec_ops(config.isa), std::move(name));
}

}  // namespace

std::unique_ptr<Kernel> make_conv_pointwise_gemm(const ConvParams& p, const float* w, const KernelConfig& config) {
  return make_gemm(p, w, config, false);
}

std::unique_ptr<Kernel> make_conv_implicit_gemm(const ConvParams& p, const float* w, const KernelConfig& config) {
  return make_gemm(p, w, config, true);
}

}  // namespace synet::compute
