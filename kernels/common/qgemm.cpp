// The packed INT8 GEMM driver; see qgemm.h for the layouts and blocking.
#include "common/qgemm.h"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

#include "common/tile_split.h"
#include "thread_pool.h"

namespace synet {

namespace {

constexpr size_t kFallbackL1 = 32 * 1024;
constexpr size_t kFallbackL2 = 512 * 1024;

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
int64_t round_up(int64_t a, int64_t b) { return ceil_div(a, b) * b; }
size_t bytes_64(int64_t n) { return static_cast<size_t>(round_up(n, 64)); }

int a_elem_bytes(const QgemmUkernel& uk) { return uk.a_layout == QgemmALayout::kS16x4 ? 2 : 1; }

// Per-thread slot: B rows from a pack callback [kc][NR], the interleaved B
// panel [kc/4][NR][4], and one int32 tile for the unsplit path.
size_t rows_bytes(const QgemmPlan& p) { return bytes_64(p.kc * p.uk.nr); }
size_t panel_bytes(const QgemmPlan& p) { return bytes_64(p.kc * p.uk.nr); }
size_t tile_bytes(const QgemmPlan& p) { return bytes_64(static_cast<int64_t>(p.uk.mr) * p.uk.nr * 4); }

// 16 columns of four rows into [16][4]: the byte interleave with the
// baseline SIMD of each architecture (SSE2 / NEON need no kernel-set flags).
inline int interleave16(const uint8_t* const r[4], int valid, uint8_t x, uint8_t* d) {
  int j = 0;
#if defined(__SSE2__)
  const __m128i xv = _mm_set1_epi8(static_cast<char>(x));
  for (; j + 16 <= valid; j += 16) {
    auto ld = [&](int q) {
      return _mm_xor_si128(_mm_loadu_si128(reinterpret_cast<const __m128i*>(r[q] + j)), xv);
    };
    const __m128i a = ld(0), b = ld(1), c = ld(2), e = ld(3);
    const __m128i ab_lo = _mm_unpacklo_epi8(a, b), ab_hi = _mm_unpackhi_epi8(a, b);
    const __m128i ce_lo = _mm_unpacklo_epi8(c, e), ce_hi = _mm_unpackhi_epi8(c, e);
    auto* o = reinterpret_cast<__m128i*>(d + 4 * j);
    _mm_storeu_si128(o + 0, _mm_unpacklo_epi16(ab_lo, ce_lo));
    _mm_storeu_si128(o + 1, _mm_unpackhi_epi16(ab_lo, ce_lo));
    _mm_storeu_si128(o + 2, _mm_unpacklo_epi16(ab_hi, ce_hi));
    _mm_storeu_si128(o + 3, _mm_unpackhi_epi16(ab_hi, ce_hi));
  }
#elif defined(__aarch64__)
  const uint8x16_t xv = vdupq_n_u8(x);
  for (; j + 16 <= valid; j += 16) {
    uint8x16x4_t v;
    v.val[0] = veorq_u8(vld1q_u8(r[0] + j), xv);
    v.val[1] = veorq_u8(vld1q_u8(r[1] + j), xv);
    v.val[2] = veorq_u8(vld1q_u8(r[2] + j), xv);
    v.val[3] = veorq_u8(vld1q_u8(r[3] + j), xv);
    vst4q_u8(d + 4 * j, v);
  }
#endif
  (void)r;
  (void)x;
  (void)d;
  return j;
}

// [g][nr][4] from rows k of `src` (element (k, j) at src[k*ld + j]); rows at
// or past kc and columns at or past `valid` become 0.
void interleave_rows(const uint8_t* src, int64_t ld, int64_t kc, int valid, int nr, uint8_t x, uint8_t* dst,
                     bool prefetch_next) {
  const int64_t groups = ceil_div(kc, 4);
  for (int64_t g = 0; g < groups; ++g) {
    const uint8_t* r[4];
    bool present[4];
    for (int q = 0; q < 4; ++q) {
      present[q] = 4 * g + q < kc;
      r[q] = present[q] ? src + (4 * g + q) * ld : src;
    }
    uint8_t* d = dst + g * nr * 4;
    if (present[3]) {
      // Rows of a raw [K][N] B are K separate streams: fetch the next
      // panel's bytes of each while this one is packed (see qim2col).
      if (prefetch_next)
        for (int q = 0; q < 4; ++q) __builtin_prefetch(r[q] + nr + 63);
      for (int j = interleave16(r, valid, x, d); j < valid; ++j) {
        d[4 * j + 0] = r[0][j] ^ x;
        d[4 * j + 1] = r[1][j] ^ x;
        d[4 * j + 2] = r[2][j] ^ x;
        d[4 * j + 3] = r[3][j] ^ x;
      }
    } else {
      for (int j = 0; j < valid; ++j)
        for (int q = 0; q < 4; ++q) d[4 * j + q] = present[q] ? static_cast<uint8_t>(r[q][j] ^ x) : 0;
    }
    if (valid < nr) std::memset(d + 4 * valid, 0, static_cast<size_t>(4 * (nr - valid)));
  }
}

// The same from a transposed source (element (k, j) at src[j*ld + k]): the 4
// bytes of one group and column are already adjacent.
void interleave_trans(const uint8_t* src, int64_t ld, int64_t kc, int valid, int nr, uint8_t x, uint8_t* dst) {
  const int64_t groups = ceil_div(kc, 4);
  for (int64_t g = 0; g < groups; ++g) {
    uint8_t* d = dst + g * nr * 4;
    const int64_t k = 4 * g;
    const int take = static_cast<int>(std::min<int64_t>(4, kc - k));
    for (int j = 0; j < valid; ++j) {
      const uint8_t* s = src + j * ld + k;
      for (int q = 0; q < 4; ++q) d[4 * j + q] = q < take ? static_cast<uint8_t>(s[q] ^ x) : 0;
    }
    if (valid < nr) std::memset(d + 4 * valid, 0, static_cast<size_t>(4 * (nr - valid)));
  }
}

// One [kc/4][nr][4] panel; nr is the kernel's NR or, for the tail panel, nr_tail.
void pack_b_panel(const QgemmPlan& plan, const QgemmB& b, int64_t col0, int64_t k0, int64_t kc, int nr,
                  uint8_t* rows, uint8_t* dst) {
  const int valid = static_cast<int>(std::clamp<int64_t>(plan.n - col0, 0, nr));
  const uint8_t x = plan.uk.b_xor;
  if (b.window != nullptr && plan.uk.pack_window != nullptr) {
    plan.uk.pack_window(*b.window, col0, k0, kc, nr, x, dst);
  } else if (b.pack != nullptr) {
    b.pack(b.pack_ctx, col0, k0, kc, nr, rows);
    interleave_rows(rows, nr, kc, valid, nr, x, dst, false);
  } else if (b.trans) {
    interleave_trans(b.data + col0 * b.ld + k0, b.ld, kc, valid, nr, x, dst);
  } else {
    interleave_rows(b.data + k0 * b.ld + col0, b.ld, kc, valid, nr, x, dst, true);
  }
}

void compute_range(const QgemmPlan& plan, const QgemmWeights& w, const QgemmB& b, const QgemmEpilogue& ep,
                   std::byte* slot, int32_t* acc, int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
  const int mr = plan.uk.mr, nr = plan.uk.nr;
  const int64_t m = plan.m, n = plan.n, k = plan.k;
  const int64_t m_panels = ceil_div(m, mr);
  const int64_t mc_panels = plan.mc / mr;
  const int64_t a_panel_elems = plan.k4 * mr * 4;
  const int esize = a_elem_bytes(plan.uk);
  auto* rows = reinterpret_cast<uint8_t*>(slot);
  auto* panel = rows + rows_bytes(plan);
  auto* own_tile = reinterpret_cast<int32_t*>(panel + panel_bytes(plan));
  const bool split = plan.split_k();
  for (int64_t k0 = 0; k0 < k; k0 += plan.kc) {
    const int64_t kc = std::min(plan.kc, k - k0);
    const bool first = k0 == 0, last = k0 + kc == k;
    for (int64_t pm0 = p0; pm0 < p1; pm0 += mc_panels) {
      const int64_t pm1 = std::min(p1, pm0 + mc_panels);
      for (int64_t q = q0; q < q1; ++q) {
        const int n_valid = static_cast<int>(std::min<int64_t>(nr, n - q * nr));
        const bool tail = plan.uk.fn_tail != nullptr && n_valid <= plan.uk.nr_tail;
        const int pnr = tail ? plan.uk.nr_tail : nr;  // the tile is [mr][pnr]
        const QgemmUkernelFn fn = tail ? plan.uk.fn_tail : plan.uk.fn;
        pack_b_panel(plan, b, q * nr, k0, kc, pnr, rows, panel);
        for (int64_t p = pm0; p < pm1; ++p) {
          const std::byte* a = w.packed.data() + (p * a_panel_elems + (k0 / 4) * mr * 4) * esize;
          // Weight panels lie K x MR bytes apart, so each call's block is a
          // fresh short stream; on the block's first N panel (later ones
          // find it in L2) the micro-kernel fetches the next one along its
          // k loop, as in the FP32 driver. lort_r50_psp INT8: -3 ms of 85.
          const std::byte* a_next = q == q0 && p + 1 < pm1 ? a + a_panel_elems * esize : a;
          int32_t* tile = split ? acc + (q * m_panels + p) * mr * nr : own_tile;
          fn(ceil_div(kc, 4), a, panel, tile, !first, a_next);
          if (last) {
            const int m_valid = static_cast<int>(std::min<int64_t>(mr, m - p * mr));
            plan.uk.epilogue(tile, pnr, w.row_offset.data() + p * mr, p * mr, q * nr, m_valid, n_valid, ep);
          }
        }
      }
    }
  }
}

// K == 0: every accumulator is its zero-point correction, which is 0 too.
void run_empty_k(const QgemmPlan& plan, const QgemmEpilogue& ep) {
  const int32_t zero_row[1] = {0};
  for (int64_t i = 0; i < plan.m; ++i)
    for (int64_t j = 0; j < plan.n; ++j) qgemm_epilogue_ref(zero_row, 0, i, j, 1, 1, ep);
}

}  // namespace

const QgemmUkernel& qgemm_ukernel(IsaLevel isa, const CpuFeatures* cpu, bool allow_dot) {
  (void)cpu;  // unused in builds without SIMD kernel sets
  (void)allow_dot;
  switch (isa) {
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512:
      return cpu != nullptr && cpu->has_avx512_vnni && allow_dot ? qgemm_ukernel_avx512_vnni()
                                                                 : qgemm_ukernel_avx512bw();
    case IsaLevel::kAvx2:
      return cpu != nullptr && cpu->has_avx_vnni && allow_dot ? qgemm_ukernel_avx_vnni() : qgemm_ukernel_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon:
      return cpu != nullptr && cpu->has_neon_dotprod && allow_dot ? qgemm_ukernel_neondot() : qgemm_ukernel_neon();
#endif
    default: return qgemm_ukernel_ref();
  }
}

size_t QgemmPlan::scratch_bytes() const {
  return (split_k() ? qgemm_acc_bytes(*this) : 0) + static_cast<size_t>(threads) * qgemm_slot_bytes(*this);
}

size_t qgemm_slot_bytes(const QgemmPlan& plan) { return rows_bytes(plan) + panel_bytes(plan) + tile_bytes(plan); }

size_t qgemm_acc_bytes(const QgemmPlan& plan) {
  return bytes_64(ceil_div(plan.m, plan.uk.mr) * ceil_div(plan.n, plan.uk.nr) * plan.uk.mr * plan.uk.nr * 4);
}

QgemmPlan qgemm_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k, int num_threads,
                     bool allow_dot) {
  return qgemm_plan(qgemm_ukernel(isa, cpu, allow_dot), cpu, m, n, k, num_threads);
}

QgemmPlan qgemm_plan(const QgemmUkernel& uk, const CpuFeatures* cpu, int64_t m, int64_t n, int64_t k,
                     int num_threads) {
  QgemmPlan p;
  p.uk = uk;
  p.m = std::max<int64_t>(m, 0);
  p.n = std::max<int64_t>(n, 0);
  p.k = std::max<int64_t>(k, 0);
  p.k4 = ceil_div(p.k, 4);
  p.threads = std::max(1, num_threads);
  const size_t l1 = cpu != nullptr && cpu->l1d_bytes != 0 ? cpu->l1d_bytes : kFallbackL1;
  const size_t l2 = cpu != nullptr && cpu->l2_bytes != 0 ? cpu->l2_bytes : kFallbackL2;
  // The B panel (kc x NR bytes) may fill L1: the weight panel streaming past
  // it is only MR x kc bytes, and every further K block is a round trip of
  // the int32 accumulators (4 bytes per output) through memory. Against half
  // of L1 this measured 4-13 % faster on lort's 30x40 layers and the PSP
  // bottleneck (AVX-512 VNNI, kc 512 -> 1024). Capped at 1024: longer blocks
  // gained nothing more, and narrow kernels (NEON's NR = 8) would otherwise
  // take all of K in one block.
  const int64_t kc_max =
      std::min<int64_t>(1024, std::max<int64_t>(64, static_cast<int64_t>(l1 / static_cast<size_t>(p.uk.nr)) / 16 * 16));
  const int64_t kk = std::max<int64_t>(p.k4 * 4, 4);
  const int64_t blocks = ceil_div(kk, kc_max);  // even K blocks: the last is not a sliver
  p.kc = round_up(ceil_div(kk, blocks), 4);
  const int64_t mc_max = std::max<int64_t>(
      p.uk.mr, static_cast<int64_t>(l2 / 2 / static_cast<size_t>(p.kc * a_elem_bytes(p.uk))) / p.uk.mr * p.uk.mr);
  p.mc = std::min(mc_max, round_up(std::max<int64_t>(p.m, 1), p.uk.mr));
  return p;
}

QgemmWeights qgemm_pack_weights(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t b_zp) {
  const int mr = plan.uk.mr;
  const int64_t panels = ceil_div(plan.m, mr);
  const int64_t elems = panels * plan.k4 * mr * 4;
  QgemmWeights out;
  out.packed = AlignedBytes(static_cast<size_t>(std::max<int64_t>(elems, 1) * a_elem_bytes(plan.uk)));
  out.row_offset.assign(static_cast<size_t>(panels * mr), 0);
  const int32_t b_bias = plan.uk.b_xor == 0x80 ? 128 : 0;
  auto at = [&](int64_t r, int64_t kk) -> int32_t {
    return r < plan.m && kk < plan.k ? static_cast<int32_t>(w[r * ldw + kk]) : 0;
  };
  auto* s8 = reinterpret_cast<int8_t*>(out.packed.data());
  auto* s16 = reinterpret_cast<int16_t*>(out.packed.data());
  // pmaddwd order within a group: (w0, w2) then (w1, w3), see ref/qgemm_ref.h.
  constexpr int kS16Order[4] = {0, 2, 1, 3};
  for (int64_t p = 0; p < panels; ++p)
    for (int64_t g = 0; g < plan.k4; ++g)
      for (int i = 0; i < mr; ++i) {
        const int64_t base = p * plan.k4 * mr * 4 + (g * mr + i) * 4;
        for (int q = 0; q < 4; ++q) {
          if (plan.uk.a_layout == QgemmALayout::kS16x4) {
            s16[base + q] = static_cast<int16_t>(at(p * mr + i, 4 * g + kS16Order[q]));
          } else {
            s8[base + q] = static_cast<int8_t>(at(p * mr + i, 4 * g + q));
          }
        }
      }
  for (int64_t r = 0; r < plan.m; ++r) {
    int64_t sum = 0;
    for (int64_t kk = 0; kk < plan.k; ++kk) sum += w[r * ldw + kk];
    // sum_k W (B - zb) = sum_k W (B - b_bias) + (b_bias - zb) sum_k W
    out.row_offset[static_cast<size_t>(r)] = static_cast<int32_t>((b_bias - b_zp) * sum);
  }
  return out;
}

void qgemm_run_range(const QgemmPlan& plan, const QgemmWeights& w, const QgemmB& b, const QgemmEpilogue& ep,
                     void* slot, int32_t* acc, int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
  if (plan.m <= 0 || plan.n <= 0 || p0 >= p1 || q0 >= q1) return;
  if (plan.k <= 0) {
    run_empty_k(plan, ep);
    return;
  }
  compute_range(plan, w, b, ep, static_cast<std::byte*>(slot), acc, p0, p1, q0, q1);
}

void qgemm_run(const QgemmPlan& plan, const QgemmWeights& w, const QgemmB& b, const QgemmEpilogue& ep, void* scratch,
               ThreadPool* pool) {
  if (plan.m <= 0 || plan.n <= 0) return;
  if (plan.k <= 0) {
    run_empty_k(plan, ep);
    return;
  }
  const int64_t m_panels = ceil_div(plan.m, plan.uk.mr), n_panels = ceil_div(plan.n, plan.uk.nr);
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max(1, std::min(plan.threads, pool_threads));
  // Split N panels when there are many (B is packed once); a few panels (a
  // small map, often with a narrow tail panel) would share out unevenly, so
  // then each thread takes its M panels across all of N.
  const bool split_n = n_panels >= 8 * t_count || m_panels < 2 * t_count;
  auto* base = static_cast<std::byte*>(scratch);
  int32_t* acc = plan.split_k() ? reinterpret_cast<int32_t*>(base) : nullptr;
  std::byte* slots = base + (plan.split_k() ? qgemm_acc_bytes(plan) : 0);
  const size_t slot = qgemm_slot_bytes(plan);
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      std::byte* s = slots + static_cast<size_t>(t) * slot;
      if (split_n) {
        for_each_share_rect(m_panels, n_panels, t, t_count, [&](int64_t p0, int64_t p1, int64_t q0, int64_t q1) {
          compute_range(plan, w, b, ep, s, acc, p0, p1, q0, q1);
        });
      } else {
        compute_range(plan, w, b, ep, s, acc, m_panels * t / t_count, m_panels * (t + 1) / t_count, 0, n_panels);
      }
    }
  });
}

}  // namespace synet
