// 3x3 stride-1 convolution (any dilation) by Winograd F(4x4,3x3); the
// algorithm and layouts are in kernels/common/winograd_f43.h.
//
// Tiles are processed in blocks of nb (a multiple of the GEMM's NR), so the
// per-run scratch (V: 36 x in_c x nb, M: 36 x out_c x nb) has a fixed bound
// however large the image. Each block is three parallel steps: input
// transform split by input channel, the 36 GEMMs split by frequency (one
// parallel_for for all of them, not 36), output transform split by output
// channel. Every element is computed by one thread in a fixed order, so the
// result does not depend on the thread count.
#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "common/sgemm.h"
#include "common/winograd_f43.h"
#include "ops/compute/conv_fast.h"
#include "thread_pool.h"

namespace synet::compute {

namespace {

// Upper bound on the V + M scratch of one block. Larger blocks reuse each
// transformed weight U[xi] (streamed from memory once per block) over more
// tiles; 64 MiB lets the 4096-channel PSP bottleneck at 30x40 run as a single
// block while ordinary layers need far less.
constexpr size_t kBlockScratchBudget = size_t{64} << 20;

int64_t round_up(int64_t a, int64_t b) { return (a + b - 1) / b * b; }

class ConvWinogradKernel final : public Kernel {
 public:
  ConvWinogradKernel(const ConvParams& p, const SgemmPlan& plan, AlignedFloats u, std::vector<WinoTile> tiles,
                     int64_t nb, const WinoTransforms& tr)
      : p_(p), plan_(plan), u_(std::move(u)), tiles_(std::move(tiles)), nb_(nb), tr_(tr),
        name_(std::string(tr.name) + "+" + plan.uk.name) {
    // Gather offsets for every tile, padded to whole blocks of nb (so each
    // block's last panel reads zeros): made once at load.
    const int64_t total = static_cast<int64_t>(tiles_.size());
    table_ld_ = round_up(round_up(total, nb_), 16);
    const size_t table = static_cast<size_t>(table_ld_ * kWinoPoints);
    gather_idx_.resize(table);
    gather_keep_.resize(table);
    const WinoGeometry geo{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
    winograd_gather_table(geo, tiles_.data(), total, table_ld_, kWinoAlpha, gather_idx_.data(), gather_keep_.data());
  }

  size_t scratch_bytes() const override {
    return static_cast<size_t>(kWinoPoints) * static_cast<size_t>(nb_) *
           static_cast<size_t>(p_.in_c + p_.out_c) * sizeof(float);
  }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    float* v = static_cast<float*>(a.scratch);
    const int64_t v_stride = p_.in_c * nb_;  // one frequency's packed B
    float* m = v + kWinoPoints * v_stride;
    const int64_t m_stride = p_.out_c * nb_;  // one frequency's [out_c][nb] result
    const WinoGeometry geo{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
    const int64_t total = static_cast<int64_t>(tiles_.size());
    const int nr = plan_.uk.nr;
    const int64_t m_panels = (p_.out_c + plan_.uk.mr - 1) / plan_.uk.mr;
    const size_t u_floats = plan_.packed_a_floats();
    for (int64_t b = 0; b < p_.batch; ++b) {
      const float* xb = x + b * p_.in_c * p_.in_h * p_.in_w;
      const int64_t y_off = b * p_.out_c * p_.out_h * p_.out_w;
      for (int64_t t0 = 0; t0 < total; t0 += nb_) {
        const int64_t n = std::min(nb_, total - t0);
        const WinoTile* tiles = tiles_.data() + t0;
        const int64_t q_count = (n + nr - 1) / nr;
        parallel_for(a.pool, p_.in_c, [&](int64_t c0, int64_t c1) {
          tr_.input(gather_idx_.data(), gather_keep_.data(), t0, q_count * nr, xb, p_.in_h * p_.in_w, c0, c1,
                    p_.in_c, nr, v, v_stride);
        });
        parallel_for(a.pool, kWinoPoints, [&](int64_t f0, int64_t f1) {
          for (int64_t f = f0; f < f1; ++f) {
            const SgemmOperand ua{u_.data() + static_cast<size_t>(f) * u_floats, 0, false, true};
            const SgemmOperand vb{v + f * v_stride, 0, false, true};
            sgemm_run_range(plan_, ua, vb, m + f * m_stride, nb_, SgemmEpilogue{}, nullptr, 0, m_panels, 0, q_count);
          }
        });
        WinoEpilogue ep;
        ep.bias = bias;
        ep.residual = residual != nullptr ? residual + y_off : nullptr;
        ep.act = p_.activation;
        ep.clip_min = p_.clip_min;
        ep.clip_max = p_.clip_max;
        parallel_for(a.pool, p_.out_c, [&](int64_t o0, int64_t o1) {
          tr_.output(geo, tiles, n, m, nb_, m_stride, o0, o1, ep, y + y_off);
        });
      }
    }
    return {};
  }

 private:
  ConvParams p_;
  SgemmPlan plan_;
  AlignedFloats u_;
  std::vector<WinoTile> tiles_;
  int64_t nb_;
  int64_t table_ld_ = 0;
  std::vector<int32_t> gather_idx_;  // winograd_gather_table
  std::vector<float> gather_keep_;
  WinoTransforms tr_;
  std::string name_;
};

}  // namespace

int64_t winograd_tile_count(const ConvParams& p) { return winograd_f43_tiles(p, nullptr, 0); }

std::vector<float> winograd_filter_planes(const ConvParams& p, const float* w, int points,
                                          void (*filter)(const float* g, float* u)) {
  std::vector<float> freq(static_cast<size_t>(points * p.out_c * p.in_c));
  const size_t plane = static_cast<size_t>(p.out_c * p.in_c);
  std::vector<float> t(static_cast<size_t>(points));
  for (int64_t oc = 0; oc < p.out_c; ++oc)
    for (int64_t ic = 0; ic < p.in_c; ++ic) {
      filter(w + (oc * p.in_c + ic) * 9, t.data());
      for (int f = 0; f < points; ++f) freq[f * plane + static_cast<size_t>(oc * p.in_c + ic)] = t[static_cast<size_t>(f)];
    }
  return freq;
}

std::unique_ptr<Kernel> make_conv_winograd(const ConvParams& p, const float* w, const KernelConfig& config) {
  const int64_t total = winograd_tile_count(p);
  std::vector<WinoTile> tiles(static_cast<size_t>(total));
  winograd_f43_tiles(p, tiles.data(), total);
  // The micro-kernel (and so the panel width) that wastes least on this many
  // tiles. Threads share the 36 GEMMs by frequency, each doing all tiles, so
  // the choice is a one-thread one; the block size is then made of its panels.
  const SgemmUkernel uk = sgemm_plan(config.isa, config.cpu, p.out_c, total, p.in_c, 1).uk;
  const int nr = uk.nr;
  const size_t per_tile = static_cast<size_t>(kWinoPoints) * static_cast<size_t>(p.in_c + p.out_c) * sizeof(float);
  const int64_t cap = std::max<int64_t>(nr, static_cast<int64_t>(kBlockScratchBudget / per_tile) / nr * nr);
  const int64_t nb = std::min(round_up(total, nr), cap);
  const SgemmPlan plan = sgemm_plan_for(uk, config.cpu, p.out_c, nb, p.in_c, config.num_threads);
  // U[xi] = (G g G^T)[xi] as a [out_c][in_c] matrix, packed as A per frequency.
  const size_t u_floats = plan.packed_a_floats();
  AlignedFloats u(u_floats * kWinoPoints);
  const std::vector<float> freq = winograd_filter_planes(p, w, kWinoPoints, winograd_f43_filter);
  const size_t plane = static_cast<size_t>(p.out_c * p.in_c);
  for (int f = 0; f < kWinoPoints; ++f)
    sgemm_pack_a(plan, freq.data() + f * plane, p.in_c, false, u.data() + static_cast<size_t>(f) * u_floats);
  return std::make_unique<ConvWinogradKernel>(p, plan, std::move(u), std::move(tiles), nb,
                                              winograd_f43_transforms(config.isa));
}

}  // namespace synet::compute
