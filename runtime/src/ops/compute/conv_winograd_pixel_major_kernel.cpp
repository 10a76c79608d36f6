// 3x3 stride-1 convolution on small maps by Winograd F(2x2,3x3) with the
// GEMMs transposed: M[xi]^T = V[xi]^T · U[xi]^T, tiles as the GEMM's M
// (broadcast) and output channels as its N (along the vector lanes), as the
// pixel-major GEMM does for direct convolution (conv_pixel_major_kernel.cpp).
//
// Why: ResNet's 14x14 stage is 16 tiles of 4x4. In the usual orientation
// (conv_winograd_kernel.cpp) the tiles run along the lanes, and 16 tiles in
// 32- or 48-wide panels are mostly padding, so those layers ran direct.
// Transposed, F(4x4) was 2x faster alone but not in the model, where its
// transformed weights (4x the direct ones, each used by only 16 rows) came
// from DRAM; F(2x2) has 49 tiles (7 panels of 8) and 16/9 of the bytes
// (winograd_f23.h).
//
// Per image:
//  1. input transform V[xi] = [in_c][tiles], split by input channel;
//  2. per frequency (threads split the 16): V[xi]^T packed as A panels, then
//     one GEMM against U[xi]^T (packed as B at load) into M[xi]^T =
//     [tiles][out_c];
//  3. per block of 16 output channels (threads split the blocks): output
//     transform with channels along the lanes, plus bias, into Y^T
//     [pixels][out_c], then that block transposed into NCHW with the residual
//     and the activation (VecOps::transpose_act, as the pixel-major GEMM).
// Every element is computed by one thread in a fixed order, so the result
// does not depend on the thread count.
//
// The transformed weights are 16/9 of the direct ones and each is used by
// only `tiles` rows, so the GEMMs stream U from memory; conv_algorithm.cpp
// weighs that against direct convolution.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/sgemm.h"
#include "common/vecops.h"
#include "common/winograd_f23.h"
#include "ops/compute/conv_fast.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

constexpr int64_t kChannelBlock = 16;  // transpose_act's block: the split never cuts one

int64_t round_up(int64_t a, int64_t b) { return (a + b - 1) / b * b; }
size_t round16(size_t n) { return (n + 15) / 16 * 16; }

class ConvWinogradPixelMajorKernel final : public Kernel {
 public:
  ConvWinogradPixelMajorKernel(const ConvParams& p, const SgemmPlan& plan, AlignedFloats u, std::vector<WinoTile> tiles,
                               int64_t tiles_pad, const Wino23Transforms& tr, const VecOps* ops)
      : p_(p), plan_(plan), u_(std::move(u)), tiles_(std::move(tiles)), tiles_pad_(tiles_pad), tr_(tr), ops_(ops),
        name_(std::string(tr.name) + "_pixmajor+" + plan.uk.name) {
    const size_t table = static_cast<size_t>(tiles_pad_ * kWino23Points);
    gather_idx_.resize(table);
    gather_keep_.resize(table);
    const WinoGeometry geo{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
    winograd_gather_table(geo, tiles_.data(), static_cast<int64_t>(tiles_.size()), tiles_pad_, kWino23Alpha,
                          gather_idx_.data(), gather_keep_.data());
  }

  size_t scratch_bytes() const override {
    return (round16(v_floats()) + round16(a_floats()) + round16(m_floats()) + round16(yt_floats())) * sizeof(float);
  }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    float* v = static_cast<float*>(a.scratch);
    float* ap = v + round16(v_floats());
    float* m = ap + round16(a_floats());
    float* yt = m + round16(m_floats());
    const WinoGeometry geo{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
    const int64_t n = static_cast<int64_t>(tiles_.size());
    const int64_t v_stride = this->v_stride();  // one frequency's V: [in_c][tiles_pad]
    const int64_t m_stride = this->m_stride();  // one frequency's M^T: [tiles][out_c]
    const size_t a_stride = plan_.packed_a_floats(), u_stride = plan_.packed_b_floats();
    const int64_t m_panels = (n + plan_.uk.mr - 1) / plan_.uk.mr, n_panels = (p_.out_c + plan_.uk.nr - 1) / plan_.uk.nr;
    const int64_t pixels = p_.out_h * p_.out_w;
    for (int64_t b = 0; b < p_.batch; ++b) {
      const float* xb = x + b * p_.in_c * p_.in_h * p_.in_w;
      const int64_t y_off = b * p_.out_c * pixels;
      // V[xi] is a plain [in_c][tiles_pad] matrix, the transposed A the GEMM packs from.
      parallel_for(a.pool, p_.in_c, [&](int64_t c0, int64_t c1) {
        tr_.input(gather_idx_.data(), gather_keep_.data(), tiles_pad_, xb, p_.in_h * p_.in_w, c0, c1, v, v_stride);
      });
      parallel_for(a.pool, kWino23Points, [&](int64_t f0, int64_t f1) {
        for (int64_t f = f0; f < f1; ++f) {
          float* af = ap + static_cast<size_t>(f) * a_stride;
          sgemm_pack_a(plan_, v + f * v_stride, tiles_pad_, true, af);
          const SgemmOperand at{af, 0, false, true};
          const SgemmOperand ut{u_.data() + static_cast<size_t>(f) * u_stride, 0, false, true};
          sgemm_run_range(plan_, at, ut, m + f * m_stride, p_.out_c, SgemmEpilogue{}, nullptr, 0, m_panels, 0,
                          n_panels);
        }
      });
      const float* res = residual != nullptr ? residual + y_off : nullptr;
      float* yb = y + y_off;
      const int64_t blocks = (p_.out_c + kChannelBlock - 1) / kChannelBlock;
      parallel_for(a.pool, blocks, [&](int64_t b0, int64_t b1) {
        const int64_t oc0 = b0 * kChannelBlock, oc1 = std::min(p_.out_c, b1 * kChannelBlock);
        tr_.output(geo, tiles_.data(), n, m, p_.out_c, m_stride, oc0, oc1, bias, yt, p_.out_c);
        ops_->transpose_act(yt, p_.out_c, pixels, res, yb, pixels, p_.activation, p_.clip_min, p_.clip_max, oc0, oc1);
      });
    }
    return {};
  }

 private:
  // Frequencies an odd number of cache lines apart (odd_cache_line_stride).
  int64_t v_stride() const { return odd_cache_line_stride(p_.in_c * tiles_pad_); }
  int64_t m_stride() const { return odd_cache_line_stride(static_cast<int64_t>(tiles_.size()) * p_.out_c); }
  size_t v_floats() const { return static_cast<size_t>(kWino23Points * v_stride()); }
  size_t a_floats() const { return static_cast<size_t>(kWino23Points) * plan_.packed_a_floats(); }
  size_t m_floats() const { return static_cast<size_t>(kWino23Points * m_stride()); }
  size_t yt_floats() const { return static_cast<size_t>(p_.out_h * p_.out_w * p_.out_c); }

  ConvParams p_;
  SgemmPlan plan_;
  AlignedFloats u_;
  std::vector<WinoTile> tiles_;
  int64_t tiles_pad_;  // tiles rounded up to a whole number of vectors
  std::vector<int32_t> gather_idx_;  // winograd_gather_table
  std::vector<float> gather_keep_;
  Wino23Transforms tr_;
  const VecOps* ops_;
  std::string name_;
};

}  // namespace

std::unique_ptr<Kernel> make_conv_winograd_pixel_major(const ConvParams& p, const float* w,
                                                       const KernelConfig& config) {
  const int64_t total = winograd_f23_tiles(p, nullptr, 0);
  std::vector<WinoTile> tiles(static_cast<size_t>(total));
  winograd_f23_tiles(p, tiles.data(), total);
  // The input transform stores whole vectors of tiles: 16 is a multiple of
  // every kernel set's width.
  const int64_t tiles_pad = round_up(total, 16);
  // M = tiles, N = out_c, K = in_c; threads share the 16 GEMMs by
  // frequency, so the kernel choice is a one-thread one.
  const SgemmPlan plan = sgemm_plan(config.isa, config.cpu, total, p.out_c, p.in_c, 1);
  // U[xi]^T element (ic, oc) = (G g G^T)[xi] of filter (oc, ic): the
  // transposed form of a [out_c][in_c] matrix, packed as B per frequency.
  const size_t u_floats = plan.packed_b_floats();
  AlignedFloats u(u_floats * kWino23Points);
  const std::vector<float> freq = winograd_filter_planes(p, w, kWino23Points, winograd_f23_filter);
  const size_t plane = static_cast<size_t>(p.out_c * p.in_c);
  for (int f = 0; f < kWino23Points; ++f)
    sgemm_pack_b(plan, freq.data() + f * plane, p.in_c, true, 1.f, u.data() + static_cast<size_t>(f) * u_floats);
  return std::make_unique<ConvWinogradPixelMajorKernel>(p, plan, std::move(u), std::move(tiles), tiles_pad,
                                                        winograd_f23_transforms(config.isa), vec_ops(config.isa));
}

}  // namespace synet::compute
