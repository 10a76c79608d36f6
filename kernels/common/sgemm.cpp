#include "common/sgemm.h"

#include <algorithm>
#include <cstring>
#include <utility>

#include "common/tile_split.h"
#include "thread_pool.h"

namespace synet {

namespace {

constexpr size_t kFallbackL1 = 32 * 1024;
constexpr size_t kFallbackL2 = 512 * 1024;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
int64_t round_up(int64_t a, int64_t b) { return ceil_div(a, b) * b; }
// Scratch regions start on 64-byte boundaries.
size_t floats_64(int64_t n) { return static_cast<size_t>(round_up(n, 16)); }

size_t slot_floats(const SgemmPlan& p) { return floats_64(p.mc * p.kc) + floats_64(p.kc * p.uk.nr); }

// A full MR-row panel of row-major A: writes d contiguously and reads MR
// rows in step, with MR a compile-time constant so the inner loop unrolls.
template <int MR>
void pack_rows(const float* a, int64_t lda, int64_t kc, float* d) {
  for (int64_t p = 0; p < kc; ++p)
    for (int i = 0; i < MR; ++i) d[p * MR + i] = a[i * lda + p];
}

bool pack_full_panel(const float* a, int64_t lda, int64_t kc, int mr, float* d) {
  switch (mr) {
    case 4: pack_rows<4>(a, lda, kc, d); return true;
    case 6: pack_rows<6>(a, lda, kc, d); return true;
    case 8: pack_rows<8>(a, lda, kc, d); return true;
    case 12: pack_rows<12>(a, lda, kc, d); return true;
    default: return false;
  }
}

// Packs rows [row0, row0+rows) x k [k0, k0+kc) of A into MR-row panels
// ([k][MR] each, `panel_stride` floats apart), zero past row M.
// A full-width, unscaled B panel (or transposed A panel): NR a compile-time
// constant, so each row is a few vector moves instead of a memcpy call (the
// call was 7 % of a 1x1 convolution's time at 30x40).
template <int NR>
void copy_rows(const float* b, int64_t ldb, int64_t kc, float* dst) {
  for (int64_t p = 0; p < kc; ++p) std::memcpy(dst + p * NR, b + p * ldb, NR * sizeof(float));
}

bool copy_full_panel(const float* b, int64_t ldb, int64_t kc, int nr, float* dst) {
  switch (nr) {
    case 6: copy_rows<6>(b, ldb, kc, dst); return true;
    case 8: copy_rows<8>(b, ldb, kc, dst); return true;
    case 12: copy_rows<12>(b, ldb, kc, dst); return true;
    case 16: copy_rows<16>(b, ldb, kc, dst); return true;
    case 32: copy_rows<32>(b, ldb, kc, dst); return true;
    case 48: copy_rows<48>(b, ldb, kc, dst); return true;
    default: return false;
  }
}

void pack_a_range(const float* a, int64_t lda, bool trans, int64_t m, int64_t row0, int64_t rows, int64_t k0,
                  int64_t kc, int mr, int64_t panel_stride, float* dst, SgemmPackAFn fast) {
  for (int64_t r = 0; r < rows; r += mr) {
    float* d = dst + (r / mr) * panel_stride;
    const int64_t i0 = row0 + r;
    const int valid = static_cast<int>(std::clamp<int64_t>(m - i0, 0, mr));
    if (trans && valid == mr && copy_full_panel(a + k0 * lda + i0, lda, kc, mr, d)) {
      // A^T stored, whole panel: the MR rows of one k are one fixed-size copy.
    } else if (trans) {
      // A^T stored: the MR rows of one k are contiguous.
      for (int64_t p = 0; p < kc; ++p) {
        const float* s = a + (k0 + p) * lda + i0;
        float* dp = d + p * mr;
        for (int i = 0; i < valid; ++i) dp[i] = s[i];
        for (int i = valid; i < mr; ++i) dp[i] = 0.f;
      }
    } else if (valid == mr && fast != nullptr) {
      fast(a + i0 * lda + k0, lda, kc, d);  // the kernel set's register transpose
    } else if (valid == mr && pack_full_panel(a + i0 * lda + k0, lda, kc, mr, d)) {
      // Interior panel: done by the fixed-MR transpose.
    } else {
      for (int i = 0; i < valid; ++i) {
        const float* s = a + (i0 + i) * lda + k0;
        for (int64_t p = 0; p < kc; ++p) d[p * mr + i] = s[p];
      }
      for (int i = valid; i < mr; ++i)
        for (int64_t p = 0; p < kc; ++p) d[p * mr + i] = 0.f;
    }
  }
}

// Packs one NR-column panel of B (columns [col0, col0+NR), k [k0, k0+kc))
// as [k][NR], zero past column N.
void pack_b_panel(const float* b, int64_t ldb, bool trans, float scale, int64_t n, int64_t col0, int64_t k0,
                  int64_t kc, int nr, float* dst) {
  const int valid = static_cast<int>(std::clamp<int64_t>(n - col0, 0, nr));
  if (!trans && scale == 1.f && valid == nr && copy_full_panel(b + k0 * ldb + col0, ldb, kc, nr, dst)) return;
  if (!trans) {
    for (int64_t p = 0; p < kc; ++p) {
      const float* s = b + (k0 + p) * ldb + col0;
      float* d = dst + p * nr;
      if (scale == 1.f) {
        std::memcpy(d, s, static_cast<size_t>(valid) * sizeof(float));
      } else {
        for (int j = 0; j < valid; ++j) d[j] = s[j] * scale;
      }
      for (int j = valid; j < nr; ++j) d[j] = 0.f;
    }
  } else {
    for (int j = 0; j < valid; ++j) {
      const float* s = b + (col0 + j) * ldb + k0;
      for (int64_t p = 0; p < kc; ++p) dst[p * nr + j] = s[p] * scale;
    }
    for (int j = valid; j < nr; ++j)
      for (int64_t p = 0; p < kc; ++p) dst[p * nr + j] = 0.f;
  }
}

bool epilogue_is_identity(const SgemmEpilogue& ep) {
  return ep.row_bias == nullptr && ep.col_bias == nullptr && ep.residual == nullptr &&
         ep.act == ConvActivation::kNone;
}

// The C tile the next micro-kernel call reads (or writes) lies a row stride
// apart per row and, once C outgrows L2 (a 2048-channel 1x1 at 30x40: 4.9 MB
// per thread), comes from L3 on every K block: request it into L2 one call
// (kc x MR x NR FMAs) ahead so its misses overlap that call's arithmetic
// instead of stalling its store. Into L2 only (T1): pulled into L1 as well it
// cost the ViT MatMuls, whose C stays in L2, a few per cent. Not on the first
// K block, which only writes C: there its 24 prefetches per call cost a
// short call more than they saved (resnet50's K = 64 1x1 layer at 56x56 on
// one thread: 0.585-0.590 ms without, 0.601-0.684 with), and resnet50 and
// vit_b16 ran 0.5-1 % faster without them (paired, both orders; the LORT
// models unchanged).
inline void prefetch_tile(const float* t, int64_t ld, int mr, int nr, int64_t rows_left) {
  const int rows = static_cast<int>(std::min<int64_t>(mr, rows_left));
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < nr; j += 16) __builtin_prefetch(t + i * ld + j, 0, 2);
}

// Where C's columns go: one row-major matrix, or column windows of it in
// buffers of their own (sgemm_run_windows). col0 must start a tile, so that
// a tile never straddles two windows.
struct CTarget {
  float* c;
  int64_t ldc;
  const SgemmColumnWindows* win;
  // Row 0 of column col0, and the row stride there.
  std::pair<float*, int64_t> column(int64_t col0) const {
    if (win == nullptr) return {c + col0, ldc};
    int w = 0;
    while (w + 1 < win->count && col0 >= win->col0[w + 1]) ++w;
    return {win->data[w] + (col0 - win->col0[w]), win->ld[w]};
  }
};

// Panels [p0,p1) x [q0,q1) of C, all of K.
void compute_range(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, const CTarget& target,
                   const SgemmEpilogue& ep, float* slot, int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
  const int mr = plan.uk.mr, nr = plan.uk.nr;
  const int64_t m = plan.m, n = plan.n, k = plan.k;
  const int64_t mc_panels = plan.mc / mr;
  float* buf_a = slot;
  float* buf_b = slot != nullptr ? slot + floats_64(plan.mc * plan.kc) : nullptr;
  const bool has_ep = !epilogue_is_identity(ep);
  for (int64_t k0 = 0; k0 < k; k0 += plan.kc) {
    const int64_t kc = std::min(plan.kc, k - k0);
    const bool first = k0 == 0, last = k0 + kc == k;
    for (int64_t pm0 = p0; pm0 < p1; pm0 += mc_panels) {
      const int64_t pm1 = std::min(p1, pm0 + mc_panels);
      const float* a_base;
      int64_t a_stride;
      if (a.packed) {
        a_base = a.data + pm0 * k * mr + k0 * mr;
        a_stride = k * mr;
      } else if (a.in_place) {
        a_base = a.data + pm0 * mr + k0 * a.ld;
        a_stride = mr;
      } else {
        a_stride = kc * mr;
        pack_a_range(a.data, a.ld, a.trans, m, pm0 * mr, (pm1 - pm0) * mr, k0, kc, mr, a_stride, buf_a,
                     plan.uk.pack_a);
        a_base = buf_a;
      }
      for (int64_t q = q0; q < q1; ++q) {
        const auto [c, ldc] = target.column(q * nr);
        const float* b_panel;
        if (b.packed) {
          b_panel = b.data + q * k * nr + k0 * nr;
        } else if (b.pack_b != nullptr) {
          b.pack_b(b.pack_ctx, q * nr, k0, kc, nr, buf_b);
          b_panel = buf_b;
        } else {
          pack_b_panel(b.data, b.ld, b.trans, 1.f, n, q * nr, k0, kc, nr, buf_b);
          b_panel = buf_b;
        }
        const int n_valid = static_cast<int>(std::min<int64_t>(nr, n - q * nr));
        // Packed B (weights, in the pixel-major convolution) is read from
        // DRAM once and then reused by every M panel: fetch the next
        // panel's block while this one is in use, a slice per M panel, so
        // the first pass over it does not stall on memory. A micro-kernel
        // with no A panel of its own to fetch takes its slice as its
        // prefetch stream (one line per MR-float k step, spread over its
        // FMAs; a stream of kc * MR floats). Issued here as a burst before
        // each call, the same prefetches stalled on the miss queue (8 % of
        // resnet50's 7x7 3x3 layer on one thread), and that layer and the
        // 1x1 ones at 7x7 ran 6-14 % slower alone in a slow hour (from 5 %
        // faster to 19 % slower in a fast one); what the stream does not cover (fewer M
        // panels than NR / MR) is still issued here.
        const char* next_b = nullptr;
        const int64_t next_lines = kc * nr * static_cast<int64_t>(sizeof(float)) / 64;
        const int64_t lines_per_tile = (next_lines + (pm1 - pm0) - 1) / (pm1 - pm0);
        const int64_t stream_lines = kc * mr * static_cast<int64_t>(sizeof(float)) / 64;
        if (b.packed && q + 1 < q1) next_b = reinterpret_cast<const char*>(b.data + (q + 1) * k * nr + k0 * nr);
        for (int64_t p = pm0; p < pm1; ++p) {
          // Prepacked A (weights) panels lie k * MR floats apart, so each
          // call's kc x MR block is a fresh short stream the hardware
          // prefetcher only picks up after the first misses. On the first
          // N panel of this block (later ones find it in L2) the micro-kernel
          // fetches the next one ahead; that is what Winograd's 36 GEMMs,
          // which reuse each weight over only two N panels, wait on.
          const float* a_cur = a_base + (p - pm0) * a_stride;
          const bool fetch_a = a.packed && q == q0 && p + 1 < pm1;
          const float* a_next = fetch_a ? a_cur + a_stride : a_cur;
          if (next_b != nullptr) {
            const int64_t l0 = (p - pm0) * lines_per_tile, l1 = std::min(next_lines, l0 + lines_per_tile);
            int64_t burst = l0;
            if (!fetch_a && l0 < l1) {
              a_next = reinterpret_cast<const float*>(next_b + l0 * 64);
              burst = std::min(l1, l0 + stream_lines);
            }
            for (int64_t l = burst; l < l1; ++l) __builtin_prefetch(next_b + l * 64, 0, 2);
          }
          if (p + 1 < pm1 && !first) prefetch_tile(c + (p + 1) * mr * ldc, ldc, mr, nr, m - (p + 1) * mr);
          if (last && ep.residual != nullptr && p + 1 < pm1)
            prefetch_tile(ep.residual + (p + 1) * mr * ep.ld_residual + q * nr, ep.ld_residual, mr, nr,
                          m - (p + 1) * mr);
          const int m_valid = static_cast<int>(std::min<int64_t>(mr, m - p * mr));
          SgemmTileEpilogue tep;
          const SgemmTileEpilogue* tep_ptr = nullptr;
          if (last && has_ep) {
            tep.row_bias = ep.row_bias ? ep.row_bias + p * mr : nullptr;
            tep.col_bias = ep.col_bias ? ep.col_bias + q * nr : nullptr;
            tep.residual = ep.residual ? ep.residual + p * mr * ep.ld_residual + q * nr : nullptr;
            tep.ld_residual = ep.ld_residual;
            tep.act = ep.act;
            tep.clip_min = ep.clip_min;
            tep.clip_max = ep.clip_max;
            tep_ptr = &tep;
          }
          if (a.in_place) {
            plan.uk.fn_strided_a(kc, a_cur, a.ld, b_panel, c + p * mr * ldc, ldc, m_valid, n_valid, !first, tep_ptr,
                                 a_next);
          } else {
            plan.uk.fn(kc, a_cur, b_panel, c + p * mr * ldc, ldc, m_valid, n_valid, !first, tep_ptr, a_next);
          }
        }
      }
    }
  }
}

}  // namespace

const SgemmUkernel& sgemm_ukernel(IsaLevel isa) {
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return sgemm_ukernel_avx512();
    case IsaLevel::kAvx2: return sgemm_ukernel_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return sgemm_ukernel_neon();
#endif
    default: return sgemm_ukernel_ref();
  }
}

const SgemmUkernel* sgemm_ukernel_narrow(IsaLevel isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
  if (isa == IsaLevel::kAvx512) return &sgemm_ukernel_avx512_narrow();
#endif
  (void)isa;
  return nullptr;
}

size_t SgemmPlan::scratch_bytes() const { return static_cast<size_t>(threads) * slot_floats(*this) * sizeof(float); }
size_t SgemmPlan::packed_a_floats() const { return static_cast<size_t>(round_up(m, uk.mr) * k); }
size_t SgemmPlan::packed_b_floats() const { return static_cast<size_t>(round_up(n, uk.nr) * k); }

SgemmPlan sgemm_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads) {
  SgemmPlan p;
  p.uk = sgemm_ukernel(isa);
  if (const SgemmUkernel* narrow = sgemm_ukernel_narrow(isa)) {
    // Multiplies the kernel computes, edge padding included. Both AVX-512
    // kernels reach 97-100 % of the FMA peak on cache-resident operands
    // (8x48 and 12x32 alike, K 256-2304), so the padding decides; the 2 %
    // margin only keeps near-ties on the wide kernel. resnet50's 14x14
    // layers (196 pixels x 256 channels: 200 x 288 padded for 8x48, 204 x 256
    // for 12x32) gained ~2 % of the model on two threads. The choice must
    // not depend on the thread count: kc follows NR, and the result is
    // bit-identical for any thread count.
    auto padded = [&](const SgemmUkernel& u) {
      return static_cast<double>(round_up(m, u.mr)) * static_cast<double>(round_up(n, u.nr));
    };
    if (m > 0 && n > 0 && 1.02 * padded(*narrow) < padded(p.uk)) p.uk = *narrow;
  }
  return sgemm_plan_for(p.uk, cpu, m, n, k, num_threads);
}

namespace {

// Even K blocks of at most kc_max (a multiple of 8), and the M block that
// keeps a packed A block (mc x kc) in half of L2.
void set_blocks(SgemmPlan& p, int64_t kc_max, size_t l2) {
  const int64_t k = std::max<int64_t>(p.k, 1);
  const int64_t blocks = ceil_div(k, kc_max);
  p.kc = std::min(k, round_up(ceil_div(k, blocks), 4));
  const int64_t mc_max =
      std::max<int64_t>(p.uk.mr, static_cast<int64_t>(l2 / 2 / (sizeof(float) * p.kc)) / p.uk.mr * p.uk.mr);
  p.mc = std::min(mc_max, round_up(std::max<int64_t>(p.m, 1), p.uk.mr));
}

size_t l2_bytes(const CpuFeatures* cpu) {
  return cpu != nullptr && cpu->l2_bytes != 0 ? cpu->l2_bytes : kFallbackL2;
}

}  // namespace

// The linear layers' A is re-packed per run and B (the weights) comes from
// DRAM once per run, so what a K block costs is another pass over C and
// another micro-kernel prologue and epilogue per tile, not B leaving L1: the
// 8x48 kernel loads 3 lines of B per 24 FMAs, which the L2 streams keep up
// with. vit_b16 in the model (2 threads, `--compare --baseline`, paired
// blocks): B panels of a quarter of L2 (fc1, qkv and the output projection
// in one K block, fc2 in three of 1024) ran 1.04-1.09x faster than panels
// in L1 (fc2 in 16 blocks of 192) in four runs. The pixel-major convolution
// (resnet50's 14x14 and 7x7 layers) gained the same way; the channel-major
// and Winograd convolutions keep sgemm_plan's rule (neutral against this
// one in resnet50's profile).
SgemmPlan sgemm_plan_linear(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads) {
  return sgemm_plan_linear_for(sgemm_plan(isa, cpu, m, n, k, num_threads).uk, cpu, m, n, k, num_threads);
}

SgemmPlan sgemm_plan_linear_for(const SgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                                int num_threads) {
  SgemmPlan p = sgemm_plan_for(uk, cpu, m, n, k, num_threads);
  const size_t l2 = l2_bytes(cpu);
  const int64_t kc_max = std::clamp<int64_t>(static_cast<int64_t>(l2 / 4 / (sizeof(float) * p.uk.nr)) / 8 * 8, 16, 1024);
  if (kc_max > p.kc) set_blocks(p, kc_max, l2);
  // All of M in one block when its packed A and one B panel fit in 90 % of
  // L2: each B panel, the weights from DRAM, then passes once per K block,
  // not once per M block. vit_b16's fc1, QKV and out_proj (197 rows by a K
  // block of 768: 614 KB, and a 147 KB panel) were blocks of 168 and 29
  // rows; in one: 1.02 and 0.96 against two in one process (paired block
  // medians, both orders); resnet50 1.01, 1.00. fc2 (K blocks of 1024: 1015
  // KB) keeps two, and in one it measured the same. The M blocks do not
  // change any sum, so the result stays the same.
  const int64_t all_rows = round_up(std::max<int64_t>(m, 1), p.uk.mr);
  const double block_bytes = static_cast<double>((all_rows + p.uk.nr) * p.kc) * sizeof(float);
  if (block_bytes <= 0.9 * static_cast<double>(l2)) p.mc = all_rows;
  return p;
}

SgemmPlan sgemm_plan_for(const SgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                         int num_threads) {
  SgemmPlan p;
  p.uk = uk;
  p.m = m;
  p.n = n;
  p.k = k;
  p.threads = std::max(1, num_threads);
  const size_t l1 = cpu != nullptr && cpu->l1d_bytes != 0 ? cpu->l1d_bytes : kFallbackL1;
  const size_t l2 = cpu != nullptr && cpu->l2_bytes != 0 ? cpu->l2_bytes : kFallbackL2;
  // Half of L1 for the B panel: the rest holds the streaming A panel and C
  // tile. Every K block reads and writes all of C once, though, so when C
  // outgrows L2 (lort's 2048-channel 1x1 layers at 30x40: 9.8 MB) those
  // round trips go to L3, and a B panel the size of L1 (half the K blocks,
  // some B reloads from L2) measured 2-4 % faster. The test is on all of C,
  // not a thread's share, so that the summation order (K blocks) and with
  // it the result do not depend on the thread count.
  const size_t c_bytes = static_cast<size_t>(std::max<int64_t>(m, 0)) * static_cast<size_t>(std::max<int64_t>(n, 0)) *
                         sizeof(float);
  // In between, a long reduction with a C that fits L2 (the ViT's fc2:
  // K = 3072 over a 197 x 768 C) makes 24 half-L1 K blocks, each re-packing
  // A and passing all of C through L2 again; three quarters of L1 measured
  // 15-20 % faster there (all of L1, 256, evicts the A panel and is slower),
  // and the same on the Winograd layers, whose K is long and C small.
  const int64_t half_l1_kc = static_cast<int64_t>(l1 / 2 / (sizeof(float) * p.uk.nr));
  const size_t b_panel_budget = c_bytes > l2 ? l1 : k > 8 * half_l1_kc ? l1 * 3 / 4 : l1 / 2;
  const int64_t kc_max =
      std::max<int64_t>(16, static_cast<int64_t>(b_panel_budget / (sizeof(float) * p.uk.nr)) / 8 * 8);
  // Even K blocks, so the last one is not a sliver.
  const int64_t blocks = ceil_div(std::max<int64_t>(k, 1), kc_max);
  p.kc = std::min(std::max<int64_t>(k, 1), round_up(ceil_div(std::max<int64_t>(k, 1), blocks), 4));
  const int64_t mc_max =
      std::max<int64_t>(p.uk.mr, static_cast<int64_t>(l2 / 2 / (sizeof(float) * p.kc)) / p.uk.mr * p.uk.mr);
  p.mc = std::min(mc_max, round_up(std::max<int64_t>(m, 1), p.uk.mr));
  return p;
}

void sgemm_pack_a(const SgemmPlan& plan, const float* a, int64_t lda, bool trans, float* dst) {
  pack_a_range(a, lda, trans, plan.m, 0, round_up(plan.m, plan.uk.mr), 0, plan.k, plan.uk.mr, plan.k * plan.uk.mr,
               dst, plan.uk.pack_a);
}

void sgemm_pack_b(const SgemmPlan& plan, const float* b, int64_t ldb, bool trans, float scale, float* dst) {
  const int nr = plan.uk.nr;
  for (int64_t q = 0; q < ceil_div(plan.n, nr); ++q)
    pack_b_panel(b, ldb, trans, scale, plan.n, q * nr, 0, plan.k, nr, dst + q * plan.k * nr);
}

size_t sgemm_slot_bytes(const SgemmPlan& plan) { return slot_floats(plan) * sizeof(float); }

void sgemm_run_range(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, float* c, int64_t ldc,
                     const SgemmEpilogue& ep, void* slot, int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
  if (plan.m <= 0 || plan.n <= 0 || plan.k <= 0 || p0 >= p1 || q0 >= q1) return;
  compute_range(plan, a, b, CTarget{c, ldc, nullptr}, ep, static_cast<float*>(slot), p0, p1, q0, q1);
}

namespace {

void run_all(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, const CTarget& target,
             const SgemmEpilogue& ep, void* scratch, ThreadPool* pool) {
  if (plan.m <= 0 || plan.n <= 0) return;
  if (plan.k <= 0) {
    // Empty reduction: C is the epilogue of zero.
    for (int64_t j = 0; j < plan.n; ++j) {
      const auto [c, ldc] = target.column(j);
      for (int64_t i = 0; i < plan.m; ++i) {
        float v = 0.f;
        if (ep.row_bias) v += ep.row_bias[i];
        if (ep.col_bias) v += ep.col_bias[j];
        if (ep.residual) v += ep.residual[i * ep.ld_residual + j];
        c[i * ldc] = sgemm_activate(ep.act, ep.clip_min, ep.clip_max, v);
      }
    }
    return;
  }
  const int64_t m_panels = ceil_div(plan.m, plan.uk.mr), n_panels = ceil_div(plan.n, plan.uk.nr);
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max(1, std::min(plan.threads, pool_threads));
  // Every thread gets whole panels. Splitting N makes each thread stream
  // all of A, splitting M all of B: when A is much the larger (a conv's
  // weights over a 7x7 or 14x14 map) split M, so the weights cross the
  // memory bus once instead of once per thread.
  bool split_n = n_panels >= t_count || n_panels >= m_panels;
  if (m_panels >= t_count && plan.m > 2 * plan.n) split_n = false;
  float* base = static_cast<float*>(scratch);
  const size_t slot = slot_floats(plan);
  // The tiles in pieces (8 a thread) that a thread finished with its own
  // takes from the back of another's (ThreadPool::parallel_for_stealing): on
  // this VM one vCPU runs 4-18 % slower than the other, and equal shares
  // waited for it. 8 only where a piece re-packs nothing another piece of
  // the same thread packs too: N pieces need A packed at load or read in
  // place (raw A is packed per call: the linear layers', all of it per N
  // range), M pieces need B packed at load; otherwise, on one thread, or
  // with a pool wider than the plan's scratch slots, one a thread.
  const bool pieces_repack = split_n ? !(a.packed || a.in_place) : !b.packed;
  const bool by_thread = pool_threads == t_count;
  const int64_t units = split_n ? m_panels * n_panels : m_panels;
  const int64_t per_thread = t_count > 1 && by_thread && !pieces_repack ? ThreadPool::kPiecesPerThread : 1;
  const int64_t pieces = std::min<int64_t>({units, t_count * per_thread, ThreadPool::kMaxItems});
  auto run_piece = [&](int64_t piece, float* s) {
    if (!split_n) {
      compute_range(plan, a, b, target, ep, s, m_panels * piece / pieces, m_panels * (piece + 1) / pieces, 0,
                    n_panels);
    } else if (pieces > t_count && n_panels >= pieces) {
      // Whole N panels when there are enough: no panel's B packed twice.
      compute_range(plan, a, b, target, ep, s, 0, m_panels, n_panels * piece / pieces, n_panels * (piece + 1) / pieces);
    } else {
      for_each_share_rect(m_panels, n_panels, piece, pieces, [&](int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
        compute_range(plan, a, b, target, ep, s, p0, p1, q0, q1);
      });
    }
  };
  auto slot_of = [&](int64_t i) { return base != nullptr ? base + static_cast<size_t>(i) * slot : nullptr; };
  if (by_thread) {
    // Scratch by executing thread (pool threads = the plan's slots).
    parallel_for_stealing(pool, pieces, [&](int64_t piece, int thread) { run_piece(piece, slot_of(thread)); });
    return;
  }
  // A pool wider than the plan: one piece per slot.
  parallel_for(pool, pieces, [&](int64_t begin, int64_t end) {
    for (int64_t piece = begin; piece < end; ++piece) run_piece(piece, slot_of(piece));
  });
}

}  // namespace

void sgemm_run(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b, float* c, int64_t ldc,
               const SgemmEpilogue& ep, void* scratch, ThreadPool* pool) {
  run_all(plan, a, b, CTarget{c, ldc, nullptr}, ep, scratch, pool);
}

bool sgemm_windows_fit(const SgemmPlan& plan, const SgemmColumnWindows& w) {
  if (w.count < 1 || w.count > SgemmColumnWindows::kMax || w.col0[0] != 0 || w.col0[w.count] != plan.n) return false;
  for (int i = 0; i < w.count; ++i) {
    if (w.col0[i + 1] <= w.col0[i] || w.ld[i] < w.col0[i + 1] - w.col0[i]) return false;
    if (i > 0 && w.col0[i] % plan.uk.nr != 0) return false;
  }
  return true;
}

void sgemm_run_windows(const SgemmPlan& plan, const SgemmOperand& a, const SgemmOperand& b,
                       const SgemmColumnWindows& c, const SgemmEpilogue& ep, void* scratch, ThreadPool* pool) {
  run_all(plan, a, b, CTarget{nullptr, 0, &c}, ep, scratch, pool);
}

}  // namespace synet
