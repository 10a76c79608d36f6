// The first convolution of an image model (few input channels, a wide
// window) by the direct row kernel of kernels/common/stem_conv.h.
//
// Per image:
//  1. the input is split into its column phases of the stride, with the
//     zero padding (and the columns the last vector of a row reads) written
//     in, the threads splitting the rows, so no tap needs a bounds check and
//     every tap of a row of outputs is one contiguous run;
//  2. each thread takes a band of output rows and writes them straight into
//     the NCHW output, bias, residual and activation included.
// Every output is computed by one thread in a fixed order, so the result
// does not depend on the thread count.
#include <algorithm>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "common/sgemm.h"
#include "common/stem_conv.h"
#include "common/vecops.h"
#include "ops/compute/conv_fast.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }

class ConvStemKernel final : public Kernel {
 public:
  ConvStemKernel(const ConvParams& p, const StemConvKernelSet& ks, const VecOps* ops, AlignedFloats w)
      : p_(p), ks_(ks), copy_even_(ops != nullptr ? ops->copy_even : nullptr), w_(std::move(w)), name_(ks.name) {
    const int64_t s = p_.stride_w;
    ph_ = std::max(p_.in_h + p_.pad_top, (p_.out_h - 1) * p_.stride_h + (p_.kernel_h - 1) * p_.dilation_h + 1);
    // Phase columns: the image's, and what the last (whole) vector of a row
    // reads at the widest tap.
    const int64_t widest = (p_.kernel_w - 1) * p_.dilation_w;
    pws_ = std::max(ceil_div(p_.in_w + p_.pad_left, s), ceil_div(p_.out_w, ks_.lanes) * ks_.lanes + widest / s + 1);
    for (int64_t c = 0; c < p_.in_c; ++c)
      for (int64_t kh = 0; kh < p_.kernel_h; ++kh)
        for (int64_t kw = 0; kw < p_.kernel_w; ++kw) {
          const int64_t col = kw * p_.dilation_w;
          off_.push_back(static_cast<int32_t>(((c * s + col % s) * ph_ + kh * p_.dilation_h) * pws_ + col / s));
        }
  }

  size_t scratch_bytes() const override { return static_cast<size_t>(p_.in_c * p_.stride_w * ph_ * pws_) * sizeof(float); }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* xs = static_cast<float*>(a.scratch);
    const int64_t in_plane = p_.in_h * p_.in_w, out_plane = p_.out_h * p_.out_w, s = p_.stride_w;
    StemConvRow row;
    row.xs = xs;
    row.w = w_.data();
    row.off = off_.data();
    row.bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    row.k = static_cast<int64_t>(off_.size());
    row.out_c = p_.out_c;
    row.out_w = p_.out_w;
    row.out_plane = out_plane;
    row.stride_h = p_.stride_h;
    row.pws = pws_;
    row.act = p_.activation;
    row.clip_min = p_.clip_min;
    row.clip_max = p_.clip_max;
    for (int64_t b = 0; b < p_.batch; ++b) {
      const float* xb = x + b * p_.in_c * in_plane;
      // Phase row (c, f, r): padded column j * s + f of padded row r.
      parallel_for(a.pool, p_.in_c * s * ph_, [&](int64_t r0, int64_t r1) {
        for (int64_t q = r0; q < r1; ++q) {
          const int64_t c = q / (s * ph_), f = q / ph_ % s, iy = q % ph_ - p_.pad_top;
          float* dst = xs + q * pws_;
          std::fill(dst, dst + pws_, 0.f);
          if (iy < 0 || iy >= p_.in_h) continue;
          const float* src = xb + c * in_plane + iy * p_.in_w;
          // Image column j * s + f - pad_left in [0, in_w).
          const int64_t j0 = std::max<int64_t>(0, ceil_div(p_.pad_left - f, s));
          const int64_t j1 = std::min(pws_, ceil_div(p_.in_w + p_.pad_left - f, s));
          if (j1 <= j0) continue;
          const float* from = src + j0 * s + f - p_.pad_left;
          if (s == 1) {
            std::memcpy(dst + j0, from, static_cast<size_t>(j1 - j0) * sizeof(float));
          } else if (s == 2 && copy_even_ != nullptr) {
            copy_even_(from, dst + j0, j1 - j0);
          } else {
            for (int64_t j = 0; j < j1 - j0; ++j) dst[j0 + j] = from[j * s];
          }
        }
      });
      row.residual = residual != nullptr ? residual + b * p_.out_c * out_plane : nullptr;
      row.y = a.outputs[0].as<float>() + b * p_.out_c * out_plane;
      parallel_for(a.pool, p_.out_h, [&](int64_t y0, int64_t y1) {
        for (int64_t oy = y0; oy < y1; ++oy) ks_.row(row, oy);
      });
    }
    return {};
  }

 private:
  ConvParams p_;
  const StemConvKernelSet& ks_;
  void (*copy_even_)(const float* src, float* dst, int64_t n);  // the stride-2 phases
  AlignedFloats w_;  // [out_c / R][K][R], K = (c, kh, kw)
  std::vector<int32_t> off_;
  int64_t ph_ = 0, pws_ = 0;
  std::string name_;
};

}  // namespace

bool conv_stem_applies(const ConvParams& p, IsaLevel isa) {
  if (isa == IsaLevel::kScalar || p.group != 1 || p.in_c > kStemMaxInputChannels) return false;
  if (p.kernel_h * p.kernel_w < 2 || p.in_c * p.kernel_h * p.kernel_w > kStemMaxTaps) return false;
  return p.out_c % stem_conv_kernels(isa).channel_block == 0;
}

std::unique_ptr<Kernel> make_conv_stem(const ConvParams& p, const float* w, const KernelConfig& config) {
  const StemConvKernelSet& ks = stem_conv_kernels(config.isa);
  const int64_t k = p.in_c * p.kernel_h * p.kernel_w, r = ks.channel_block;
  AlignedFloats packed(static_cast<size_t>(k * p.out_c));
  // OIHW w[oc][t] -> [oc / R][t][oc % R]: a tap's R weights are adjacent.
  for (int64_t oc = 0; oc < p.out_c; ++oc)
    for (int64_t t = 0; t < k; ++t) packed.data()[(oc / r * k + t) * r + oc % r] = w[oc * k + t];
  return std::make_unique<ConvStemKernel>(p, ks, vec_ops(config.isa), std::move(packed));
}

}  // namespace synet::compute
