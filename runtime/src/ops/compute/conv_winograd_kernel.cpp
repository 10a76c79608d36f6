// 3x3 stride-1 convolution (any dilation) by Winograd F(4x4,3x3); the
// algorithm and layouts are in kernels/common/winograd_f43.h.
//
// Tiles are processed in blocks of nb (a multiple of the GEMM's NR), so the
// per-run scratch (V: 36 x in_c x nb, M: 36 x out_c x nb) has a fixed bound
// however large the image. Two schedules, chosen per layer at load:
//
//  - by stage (deep layers): each block is three parallel steps: input
//    transform split by input channel, the 36 GEMMs split by frequency (one
//    parallel_for for all of them, not 36), output transform split by output
//    channel. Each thread reads only its share of the transformed weights U,
//    which for a 512-channel layer are 38 MB; but V and M cross between the
//    cores twice per block.
//  - by tiles (U fits in L2, enough tiles): each thread takes a contiguous
//    range of tile panels, a band of the image, and runs all three steps on
//    its own blocks in its own scratch, sized to stay in its L2. One
//    parallel region per image and no barrier; every thread rereads U, which
//    is cheap only because it is small. ResNet's 64-channel 3x3 at 56x56
//    (U 590 KB, 4.4 MB of V and M by stage) scaled 1.2-1.4x from one thread
//    to two by stage. Panels that do not divide evenly between the threads
//    are done by each thread for its own output channels (the input
//    transform of those panels is then done on every thread).
//
// Every element is computed by one thread in a fixed order with the same
// GEMM plan (a thread's share of M panels or N panels does not change any
// element's sum), so the result does not depend on the thread count.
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

// How a layer's tiles are shared out (see the top of this file).
struct WinoSchedule {
  bool by_tiles = false;
  int64_t nb = 0;       // tiles per block, a multiple of NR
  int64_t threads = 1;  // by tiles: scratch slots (one block each)
};

class ConvWinogradKernel final : public Kernel {
 public:
  ConvWinogradKernel(const ConvParams& p, const SgemmPlan& plan, AlignedFloats u, std::vector<WinoTile> tiles,
                     const WinoSchedule& sched, const WinoTransforms& tr)
      : p_(p), plan_(plan), u_(std::move(u)), tiles_(std::move(tiles)), sched_(sched), tr_(tr),
        name_(std::string(tr.name) + "+" + plan.uk.name + (sched.by_tiles ? "/by-tiles" : "")) {
    // Gather offsets for every tile, padded to whole blocks of nb (so each
    // block's last panel reads zeros): made once at load.
    const int64_t total = static_cast<int64_t>(tiles_.size());
    table_ld_ = round_up(round_up(total, sched_.nb), 16);
    const size_t table = static_cast<size_t>(table_ld_ * kWinoPoints);
    gather_idx_.resize(table);
    gather_keep_.resize(table);
    const WinoGeometry geo{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
    winograd_gather_table(geo, tiles_.data(), total, table_ld_, kWinoAlpha, gather_idx_.data(), gather_keep_.data());
  }

  size_t scratch_bytes() const override {
    return block_floats() * static_cast<size_t>(sched_.by_tiles ? sched_.threads : 1) * sizeof(float);
  }
  const char* name() const override { return name_.c_str(); }

  Status run(const KernelArgs& a) override {
    const float* x = a.inputs[0].as<const float>();
    const float* bias = a.inputs.size() > 2 ? a.inputs[2].as<const float>() : nullptr;
    const float* residual = a.inputs.size() > 3 ? a.inputs[3].as<const float>() : nullptr;
    float* y = a.outputs[0].as<float>();
    float* scratch = static_cast<float*>(a.scratch);
    for (int64_t b = 0; b < p_.batch; ++b) {
      Image img;
      img.x = x + b * p_.in_c * p_.in_h * p_.in_w;
      img.y = y + b * p_.out_c * p_.out_h * p_.out_w;
      img.ep.bias = bias;
      img.ep.residual = residual != nullptr ? residual + b * p_.out_c * p_.out_h * p_.out_w : nullptr;
      img.ep.act = p_.activation;
      img.ep.clip_min = p_.clip_min;
      img.ep.clip_max = p_.clip_max;
      if (sched_.by_tiles)
        run_by_tiles(img, scratch, a.pool);
      else
        run_by_stage(img, scratch, a.pool);
    }
    return {};
  }

 private:
  struct Image {
    const float* x;
    float* y;
    WinoEpilogue ep;
  };

  // V (36 frequencies of in_c x nb) then M (36 of out_c x nb), in whole
  // cache lines so that by-tiles slots of different threads never share one.
  size_t block_floats() const { return static_cast<size_t>(kWinoPoints * (v_stride() + m_stride())); }
  // One frequency's packed B in V, and its [out_c][nb] result in M, an odd
  // number of cache lines apart (odd_cache_line_stride).
  int64_t v_stride() const { return odd_cache_line_stride(p_.in_c * sched_.nb); }
  int64_t m_stride() const { return odd_cache_line_stride(p_.out_c * sched_.nb); }
  WinoGeometry geometry() const {
    return WinoGeometry{p_.in_h, p_.in_w, p_.out_h, p_.out_w, p_.dilation_h, p_.dilation_w};
  }

  int64_t m_panels() const { return (p_.out_c + plan_.uk.mr - 1) / plan_.uk.mr; }

  // The 36 GEMMs M[f] = U[f] V[f] for frequencies [f0, f1), over q_count
  // panels of tiles and output-channel panels [p0, p1).
  void gemms(const float* v, float* m, int64_t f0, int64_t f1, int64_t q_count, int64_t p0, int64_t p1) const {
    const size_t u_floats = plan_.packed_a_floats();
    for (int64_t f = f0; f < f1; ++f) {
      const SgemmOperand ua{u_.data() + static_cast<size_t>(f) * u_floats, 0, false, true};
      const SgemmOperand vb{v + f * v_stride(), 0, false, true};
      sgemm_run_range(plan_, ua, vb, m + f * m_stride(), sched_.nb, SgemmEpilogue{}, nullptr, p0, p1, 0, q_count);
    }
  }

  void run_by_stage(const Image& img, float* v, ThreadPool* pool) const {
    float* m = v + kWinoPoints * v_stride();
    const WinoGeometry geo = geometry();
    const int64_t total = static_cast<int64_t>(tiles_.size());
    const int nr = plan_.uk.nr;
    for (int64_t t0 = 0; t0 < total; t0 += sched_.nb) {
      const int64_t n = std::min(sched_.nb, total - t0);
      const int64_t q_count = (n + nr - 1) / nr;
      parallel_for(pool, p_.in_c, [&](int64_t c0, int64_t c1) {
        tr_.input(geo, tiles_.data(), gather_idx_.data(), gather_keep_.data(), t0, n, q_count * nr, img.x, p_.in_h * p_.in_w, c0, c1,
                  p_.in_c, nr, v, v_stride());
      });
      parallel_for(pool, kWinoPoints, [&](int64_t f0, int64_t f1) { gemms(v, m, f0, f1, q_count, 0, m_panels()); });
      parallel_for(pool, p_.out_c, [&](int64_t o0, int64_t o1) {
        tr_.output(geo, tiles_.data() + t0, n, m, sched_.nb, m_stride(), o0, o1, img.ep, img.y);
      });
    }
  }

  void run_by_tiles(const Image& img, float* scratch, ThreadPool* pool) const {
    const WinoGeometry geo = geometry();
    const int64_t total = static_cast<int64_t>(tiles_.size());
    const int nr = plan_.uk.nr;
    const int64_t panels = (total + nr - 1) / nr, block_panels = sched_.nb / nr;
    const int64_t pool_threads = pool != nullptr ? pool->num_threads() : 1;
    const int64_t shares = std::max<int64_t>(1, std::min({sched_.threads, pool_threads, panels}));
    // Whole panels are dealt evenly; the panels left over (fewer than the
    // shares) are done by every share for its own output channels. Dealt
    // whole, resnet50's 56x56 layers (5 panels of 48 tiles) gave one thread
    // three panels of GEMMs and the other two.
    const int64_t dealt = panels / shares * shares;
    parallel_for(pool, shares, [&](int64_t s0, int64_t s1) {
      for (int64_t s = s0; s < s1; ++s) {
        float* v = scratch + static_cast<size_t>(s) * block_floats();
        float* m = v + kWinoPoints * v_stride();
        auto block = [&](int64_t q, int64_t q_count, int64_t p0, int64_t p1) {
          const int64_t t0 = q * nr, n = std::min(q_count * nr, total - t0);
          tr_.input(geo, tiles_.data(), gather_idx_.data(), gather_keep_.data(), t0, n, q_count * nr, img.x, p_.in_h * p_.in_w, 0,
                    p_.in_c, p_.in_c, nr, v, v_stride());
          gemms(v, m, 0, kWinoPoints, q_count, p0, p1);
          tr_.output(geo, tiles_.data() + t0, n, m, sched_.nb, m_stride(), p0 * plan_.uk.mr,
                     std::min(p_.out_c, p1 * plan_.uk.mr), img.ep, img.y);
        };
        for (int64_t q = dealt * s / shares, q_end = dealt * (s + 1) / shares; q < q_end; q += block_panels)
          block(q, std::min(block_panels, q_end - q), 0, m_panels());
        const int64_t p0 = m_panels() * s / shares, p1 = m_panels() * (s + 1) / shares;
        if (p0 < p1)
          for (int64_t q = dealt; q < panels; q += block_panels) block(q, std::min(block_panels, panels - q), p0, p1);
      }
    });
  }

  ConvParams p_;
  SgemmPlan plan_;
  AlignedFloats u_;
  std::vector<WinoTile> tiles_;
  WinoSchedule sched_;
  int64_t table_ld_ = 0;
  std::vector<int32_t> gather_idx_;  // winograd_gather_table
  std::vector<float> gather_keep_;
  WinoTransforms tr_;
  std::string name_;
};

// By tiles when the transformed weights fit in L2 (every thread rereads
// them once per block) and there are panels enough for a share each on a
// few threads; otherwise by stage. Neither test looks at the thread count,
// so the schedule, and with it the result, is the same for any.
constexpr int64_t kByTilesMinPanels = 4;

WinoSchedule winograd_schedule(const ConvParams& p, int64_t total, int nr, size_t per_tile,
                               const KernelConfig& config) {
  const size_t l2 = config.cpu != nullptr && config.cpu->l2_bytes != 0 ? config.cpu->l2_bytes : size_t{512} << 10;
  const size_t u_bytes = static_cast<size_t>(kWinoPoints) * static_cast<size_t>(p.in_c * p.out_c) * sizeof(float);
  const int64_t panels = (total + nr - 1) / nr;
  WinoSchedule s;
  if (u_bytes <= l2 && panels >= kByTilesMinPanels) {
    // A block's V and M in half of L2, U and the image band in the rest.
    s.by_tiles = true;
    const int64_t block_panels = std::max<int64_t>(1, static_cast<int64_t>(l2 / 2 / (per_tile * nr)));
    s.nb = std::min(block_panels, panels) * nr;
    s.threads = std::max(1, config.num_threads);
    return s;
  }
  const int64_t cap = std::max<int64_t>(nr, static_cast<int64_t>(kBlockScratchBudget / per_tile) / nr * nr);
  s.nb = std::min(round_up(total, nr), cap);
  return s;
}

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
  // tiles; the block size is then made of its panels.
  const SgemmUkernel uk = sgemm_plan(config.isa, config.cpu, p.out_c, total, p.in_c, 1).uk;
  const int nr = uk.nr;
  const size_t per_tile = static_cast<size_t>(kWinoPoints) * static_cast<size_t>(p.in_c + p.out_c) * sizeof(float);
  const WinoSchedule sched = winograd_schedule(p, total, nr, per_tile, config);
  const SgemmPlan plan =
      sgemm_plan_for(uk, config.cpu, p.out_c, sched.nb, p.in_c, sched.by_tiles ? 1 : config.num_threads);
  // U[xi] = (G g G^T)[xi] as a [out_c][in_c] matrix, packed as A per frequency.
  const size_t u_floats = plan.packed_a_floats();
  AlignedFloats u(u_floats * kWinoPoints);
  const std::vector<float> freq = winograd_filter_planes(p, w, kWinoPoints, winograd_f43_filter);
  const size_t plane = static_cast<size_t>(p.out_c * p.in_c);
  for (int f = 0; f < kWinoPoints; ++f)
    sgemm_pack_a(plan, freq.data() + f * plane, p.in_c, false, u.data() + static_cast<size_t>(f) * u_floats);
  return std::make_unique<ConvWinogradKernel>(p, plan, std::move(u), std::move(tiles), sched,
                                              winograd_f43_transforms(config.isa));
}

}  // namespace synet::compute
