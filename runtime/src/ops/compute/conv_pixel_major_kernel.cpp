// Convolution as the transposed GEMM, for small maps: Yᵀ[pixel, oc] =
// colsᵀ[pixel, :] · Wᵀ[:, oc]. The output channels run along the vector
// lanes (B = Wᵀ, packed once at load) and the pixels are broadcast (A =
// colsᵀ), as in NCHWc engines. At 7x7 = 49 or 14x14 = 196 pixels the usual
// orientation (pixels along the lanes) pads 49 pixels to 64 and streams the
// weights as broadcasts with almost no reuse; here 49 pixels are 7 panels
// of 8 (12 % padding) and each packed weight panel stays in L1 while all of
// the pixel panels pass it.
//
// Per image and group:
//  1. im2col(X)ᵀ is packed once, straight into the GEMM's A panels
//     (im2col_pack_a), the threads splitting K; packing inside the GEMM
//     would repeat it per thread and per K block. A 1x1 stride-1 layer has
//     nothing to pack, im2col(X)ᵀ being X: where the set's micro-kernel can
//     read A in place (fn_strided_a: a panel's MR pixels of each channel
//     are contiguous in NCHW), it reads X directly, with no packing and no
//     barrier before the GEMM (resnet50's 1x1 layers at 14x14 and 7x7:
//     their profile sum 8.02-8.18 ms against 8.15-8.46, three alternated
//     rounds; the 1024->256 layer alone on 2 threads 0.30 against 0.40 ms);
//  2. the GEMM writes Yᵀ with bias (and the activation when there is no
//     residual) into scratch, [pixels][oc];
//  3. Yᵀ is transposed into the NCHW output, adding the residual and
//     applying the activation on the way.
// Steps 2 and 3 share one parallel region: each thread takes whole panels
// of output channels (all pixels) and transposes the columns it has just
// computed, so Yᵀ never crosses between cores and there is no barrier
// between the two (the GEMM's own split can cut a panel between threads).
#include <algorithm>
#include <string>
#include <utility>

#include "common/conv_im2col.h"
#include "common/sgemm.h"
#include "common/vecops.h"
#include "ops/compute/conv_fast.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

size_t round16(size_t n) { return (n + 15) / 16 * 16; }

// The threads here take whole N panels (output channels), so an odd panel
// count leaves one share a panel longer on two threads: resnet50's 512
// channels are 11 panels of 48 (6 and 5) but 16 of 32. The kernel that
// computes fewer multiplies with its panels rounded up to an even count
// wins (the same 2 % margin for the wide kernel as sgemm_plan's rule). Not
// a function of the thread count, so neither is the result. Layer4's 3x3
// layers (49 pixels x 512) then take 12x32: 3.16-3.25 ms against
// 3.46-3.50 ms for the three in the profile (three alternated rounds).
const SgemmUkernel& pixel_major_ukernel(IsaLevel isa, int64_t m, int64_t n) {
  const SgemmUkernel& wide = sgemm_ukernel(isa);
  const SgemmUkernel* narrow = sgemm_ukernel_narrow(isa);
  if (narrow == nullptr || m < 1 || n < 1) return wide;
  auto padded = [&](const SgemmUkernel& u) {
    const int64_t panels = (n + u.nr - 1) / u.nr;
    const int64_t even = panels > 1 ? (panels + 1) / 2 * 2 : panels;
    return static_cast<double>((m + u.mr - 1) / u.mr * u.mr) * static_cast<double>(even * u.nr);
  };
  return 1.02 * padded(*narrow) < padded(wide) ? *narrow : wide;
}

class ConvPixelMajorKernel final : public Kernel {
 public:
  ConvPixelMajorKernel(const ConvParams& p, const SgemmPlan& plan, AlignedFloats w, const VecOps* ops, std::string name)
      : p_(p), plan_(plan), w_(std::move(w)), ops_(ops), name_(std::move(name)),
        in_place_(conv_is_pointwise(p) && plan.uk.fn_strided_a != nullptr) {}

  // Both GEMM operands are packed (or A read in place), so the GEMM needs no
  // per-thread slot.
  size_t scratch_bytes() const override { return (round16(cols_floats()) + round16(yt_floats())) * sizeof(float); }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    float* cols = static_cast<float*>(a.scratch);
    float* yt = cols + round16(cols_floats());
    const int64_t in_plane = p_.in_h * p_.in_w, pixels = p_.out_h * p_.out_w;
    const int64_t cin_g = p_.in_c / p_.group, cout_g = p_.out_c / p_.group;
    const int64_t k = plan_.k;
    const size_t b_floats = plan_.packed_b_floats();
    const int64_t ld_yt = yt_stride();
    for (int64_t b = 0; b < p_.batch; ++b) {
      for (int64_t g = 0; g < p_.group; ++g) {
        const float* xg = x + (b * p_.in_c + g * cin_g) * in_plane;
        const int64_t y_off = (b * p_.out_c + g * cout_g) * pixels;
        const Im2colSource src{&p_, xg, ops_ != nullptr ? ops_->copy_even : nullptr};
        if (!in_place_)
          parallel_for(a.pool, k, [&](int64_t k0, int64_t k1) { im2col_pack_a(src, plan_.uk.mr, k0, k1, cols); });
        SgemmEpilogue ep;
        ep.col_bias = bias != nullptr ? bias + g * cout_g : nullptr;
        if (residual == nullptr) {
          ep.act = p_.activation;
          ep.clip_min = p_.clip_min;
          ep.clip_max = p_.clip_max;
        }
        // A 1x1 stride-1 layer's im2col(X)ᵀ is X itself: the micro-kernel reads
        // a panel's MR pixels of each channel where they lie.
        const SgemmOperand at = in_place_ ? SgemmOperand{xg, in_plane, true, false, nullptr, nullptr, true}
                                          : SgemmOperand{cols, 0, false, true};
        const SgemmOperand wt{w_.data() + static_cast<size_t>(g) * b_floats, 0, false, true};
        const float* res = residual != nullptr ? residual + y_off : nullptr;
        float* yg = y + y_off;
        // Without a residual the GEMM has applied the activation already.
        const ConvActivation act = res != nullptr ? p_.activation : ConvActivation::kNone;
        const int64_t m_panels = (plan_.m + plan_.uk.mr - 1) / plan_.uk.mr;
        const int64_t n_panels = (cout_g + plan_.uk.nr - 1) / plan_.uk.nr;
        const int64_t shares = std::min<int64_t>(plan_.threads, n_panels);
        parallel_for(a.pool, shares, [&](int64_t s0, int64_t s1) {
          for (int64_t s = s0; s < s1; ++s) {
            const int64_t q0 = n_panels * s / shares, q1 = n_panels * (s + 1) / shares;
            sgemm_run_range(plan_, at, wt, yt, ld_yt, ep, nullptr, 0, m_panels, q0, q1);
            // Elementwise after the transpose, so any channel range gives the same bits.
            ops_->transpose_act(yt, ld_yt, pixels, res, yg, pixels, act, p_.clip_min, p_.clip_max,
                                q0 * plan_.uk.nr, std::min(cout_g, q1 * plan_.uk.nr));
          }
        });
      }
    }
    return {};
  }

 private:
  size_t cols_floats() const { return in_place_ ? 0 : plan_.packed_a_floats(); }
  // Yᵀ's rows (pixels) an odd number of cache lines apart: transpose_act
  // reads 16 of them at a time and the GEMM's tiles store 8 or 12, which at
  // 1024 or 2048 output channels (4 or 8 KB) all fell into one L1 set.
  int64_t yt_stride() const { return odd_cache_line_stride(plan_.n); }
  size_t yt_floats() const { return static_cast<size_t>(plan_.m * yt_stride()); }

  ConvParams p_;
  SgemmPlan plan_;
  AlignedFloats w_;
  const VecOps* ops_;
  std::string name_;
  bool in_place_;  // A read from X by the kernel's fn_strided_a, not packed
};

}  // namespace

std::unique_ptr<Kernel> make_conv_pixel_major_gemm(const ConvParams& p, const float* w, const KernelConfig& config) {
  const int64_t cin_g = p.in_c / p.group, cout_g = p.out_c / p.group;
  const int64_t k = cin_g * p.kernel_h * p.kernel_w;
  // A linear layer's blocking (B panels streamed from L2, K blocks up to
  // 1024 deep): both operands are packed for the whole K, so a K block costs
  // only another pass over Yᵀ and another tile prologue per call. resnet50's
  // 14x14 and 7x7 layers (K = 1024-4608) went from 24-36 blocks to 1-5:
  // layers 3-4 1.3-2.6 ms faster in three alternated profiles, the model
  // 1.03x in one process against the L1 rule (`--compare --baseline`, both
  // orders); kc caps of 640-2048 measured the same, 384 slower.
  const int64_t pixels = p.out_h * p.out_w;
  const SgemmPlan plan = sgemm_plan_linear_for(pixel_major_ukernel(config.isa, pixels, cout_g), config.cpu, pixels,
                                               cout_g, k, config.num_threads);
  const size_t b_floats = plan.packed_b_floats();
  AlignedFloats packed(b_floats * static_cast<size_t>(p.group));
  // Wᵀ element (k, oc) is OIHW w[oc][k]: the transposed form of the group's rows.
  for (int64_t g = 0; g < p.group; ++g)
    sgemm_pack_b(plan, w + g * cout_g * k, k, true, 1.f, packed.data() + static_cast<size_t>(g) * b_floats);
  std::string name = std::string("conv_f32_pixmajor__") + plan.uk.name;
  return std::make_unique<ConvPixelMajorKernel>(p, plan, std::move(packed), vec_ops(config.isa),
                                                std::move(name));
}

}  // namespace synet::compute
