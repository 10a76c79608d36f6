// Depthwise convolution kernel: channels split across the pool, the
// per-channel work in kernels/common/depthwise_conv_impl.h.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/depthwise_conv.h"
#include "ops/compute/conv_fast.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

class ConvDepthwiseKernel final : public Kernel {
 public:
  ConvDepthwiseKernel(const ConvParams& p, const DepthwiseKernelSet& k) : p_(p), k_(k) {
    if (depthwise_flat_applies(p_)) {
      masks_.resize(static_cast<size_t>(p_.kernel_w * p_.out_h * p_.out_w));
      depthwise_column_masks(p_, masks_.data());
    }
  }
  const char* name() const override { return k_.name; }
  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* w = a.inputs[1].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    const int64_t in_img = p_.in_c * p_.in_h * p_.in_w, out_img = p_.out_c * p_.out_h * p_.out_w;
    // One index space over batch x channel so small batches still split.
    parallel_for(a.pool, p_.batch * p_.in_c, [&](int64_t i0, int64_t i1) {
      for (int64_t i = i0; i < i1;) {
        const int64_t b = i / p_.in_c, c0 = i % p_.in_c;
        const int64_t c1 = std::min(p_.in_c, c0 + (i1 - i));
        const float* res = residual != nullptr ? residual + b * out_img : nullptr;
        if (!masks_.empty())
          k_.flat(p_, x + b * in_img, w, bias, res, y + b * out_img, c0, c1, masks_.data());
        else
          k_.fn(p_, x + b * in_img, w, bias, res, y + b * out_img, c0, c1);
        i += c1 - c0;
      }
    });
    return {};
  }

 private:
  ConvParams p_;
  DepthwiseKernelSet k_;
  std::vector<float> masks_;  // empty unless the flat variant applies
};

}  // namespace

std::unique_ptr<Kernel> make_conv_depthwise(const ConvParams& p, const float*, const KernelConfig& config) {
  return std::make_unique<ConvDepthwiseKernel>(p, depthwise_conv_kernels(config.isa));
}

}  // namespace synet::compute
