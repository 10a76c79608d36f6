// Flash attention written once over VecF and compiled per kernel set
// (anonymous namespace: see vec.h). The algorithm and scratch contract are in
// common/attention.h; this file is the register tiling.
//
// Register plan (L = VecF lanes, R = kRows query rows):
//   scores  S[R][NV·L] += Q[i][d] (broadcast) · Kᵀ[d][NV·L] (NV vector loads)
//           R·NV accumulators; per d: NV loads + R broadcasts feed R·NV FMAs.
//   output  O[R][CV·L] += P[i][j] (broadcast) · V[j][CV·L] (CV vector loads)
//           R·CV accumulators, the same ratio, one key per step.
// avx512: 6 x 64 keys and 6 x 64 outputs (24 zmm accumulators of 32);
// avx2:   6 x 16 (12 ymm of 16); neon: 6 x 16 (24 q of 32); 1-lane: 4 x 2.
// Row counts (query tails) and vector counts (key / D_v tails) are template
// parameters, so every tail runs the same unrolled code with fewer rows.
//
// Slot layout (floats, each part 64-byte aligned):
//   kt  ceil(S_k / key_chunk) panels of [D][key_chunk]  Kᵀ of one batch·head
//   s   [R][key_tile]                                    one score / P tile
//   o   [R][round_up(D_v, L)]                            unnormalised output
// Reads nothing outside Q, K, V; writes only Y and the slot.
#pragma once

// GCC 12 reports -W(maybe-)uninitialized inside the AVX-512 intrinsics that
// vec.h's round_nearest / pow2i / reduce_max / reduce_add expand to (their
// `__Y = __Y` placeholder sources, which the instructions never read). The
// state is tracked by source location, so it is set around vec.h's first
// inclusion (which brings in immintrin.h) and covers only those lines.
#pragma GCC diagnostic push
#if !defined(__clang__)  // GCC's warning group; clang has none of that name
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#pragma GCC diagnostic ignored "-Wuninitialized"
#include "common/vec.h"
#pragma GCC diagnostic pop

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <type_traits>

#include "common/attention.h"
#include "common/vec_exp2.h"
#include "common/vec_transpose.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kL = VecF::kLanes;
#if defined(SYNET_VEC_AVX512) || defined(SYNET_VEC_NEON)
constexpr int kRows = 6, kKeyVecs = 4, kDvVecs = 4;
#elif defined(SYNET_VEC_AVX2)
constexpr int kRows = 6, kKeyVecs = 2, kDvVecs = 2;
#else
constexpr int kRows = 4, kKeyVecs = 2, kDvVecs = 2;
#endif
constexpr int kKeyChunk = kKeyVecs * kL;
// 128 keys per softmax step: the rescale of O costs R·D_v/L loads, muls and
// stores per step against 128·R·D_v/L FMAs, and a P tile is 3 KiB.
constexpr int kKeyTile = 128;
static_assert(kKeyTile % kKeyChunk == 0, "a key tile is whole K panels");

inline int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
inline int64_t floats64(int64_t n) { return ceil_div(n, 16) * 16; }

struct SlotLayout {
  int64_t kt = 0, s = 0, o = 0, v = 0, total = 0;  // offsets in floats; v: token-major V only
  int64_t ldo = 0;                                  // O row stride: D_v rounded up to L
};

inline SlotLayout slot_layout(const AttentionParams& p) {
  SlotLayout s;
  s.ldo = ceil_div(p.d_v, kL) * kL;
  s.s = floats64(ceil_div(p.s_k, kKeyChunk) * p.d * kKeyChunk);
  s.o = s.s + floats64(int64_t{kRows} * kKeyTile);
  s.v = s.o + floats64(kRows * s.ldo);
  // Token-major V rows are heads·D_v apart; at vit_b16's 3 KiB stride one
  // head's 197 rows fall into 16 L1 sets and thrash as every query block
  // rereads them, so each head's V is copied out contiguous with its Kᵀ.
  s.total = s.v + (p.heads > 1 ? floats64(p.s_k * p.d_v) : 0);
  return s;
}

size_t attention_slot_floats(const AttentionParams& p) { return static_cast<size_t>(slot_layout(p).total); }

// Calls f(std::integral_constant<int, n>) for the runtime n in [N, Max].
template <int N, int Max, class F>
inline void with_const(int n, F&& f) {
  if constexpr (N <= Max) {
    if (n == N) {
      f(std::integral_constant<int, N>{});
      return;
    }
    with_const<N + 1, Max>(n, f);
  }
}

// Kᵀ of one batch·head (k at its first element) into key_chunk-wide
// panels, zero past S_k.
void pack_kt(const AttentionParams& p, const float* k, float* kt) {
  const int64_t d = p.d, ldk = attention_ld(p, d);
  for (int64_t j0 = 0; j0 < p.s_k; j0 += kKeyChunk) {
    float* dst = kt + (j0 / kKeyChunk) * d * kKeyChunk;
    const int valid = static_cast<int>(std::min<int64_t>(kKeyChunk, p.s_k - j0));
    if (p.k_transposed) {
      // Already [D, S_k]: each panel row is a contiguous run of one K column.
      for (int64_t dd = 0; dd < d; ++dd) {
        const float* src = k + dd * p.s_k + j0;
        float* row = dst + dd * kKeyChunk;
        for (int c = 0; c < kKeyChunk; c += kL) {
          const int n = std::clamp(valid - c, 0, kL);
          (n == kL ? VecF::load(src + c) : VecF::load_n(src + c, n)).store(row + c);
        }
      }
      continue;
    }
    // [S_k, D]: L x L blocks (L keys x L of D) transposed in registers; keys
    // past S_k load as zero rows, so the padding is written by the same stores.
    for (int c = 0; c < kKeyChunk; c += kL) {
      const int nk = std::clamp(valid - c, 0, kL);
      if (p.heads > 1) {
        // Token-major rows lie H·D floats apart, a stride the hardware
        // prefetcher does not follow across 16 rows: fetch the next L keys'
        // rows while these are transposed.
        const int64_t next = j0 + c + kL;
        for (int i = 0; i < kL && next + i < p.s_k; ++i)
          for (int64_t b = 0; b < d * static_cast<int64_t>(sizeof(float)); b += 64)
            __builtin_prefetch(reinterpret_cast<const char*>(k + (next + i) * ldk) + b, 0, 3);
      }
      for (int64_t d0 = 0; d0 < d; d0 += kL) {
        const int dn = static_cast<int>(std::min<int64_t>(kL, d - d0));
        VecF r[kL];
        for (int i = 0; i < kL; ++i) {
          if (i >= nk) {
            r[i] = VecF::zero();
            continue;
          }
          const float* src = k + (j0 + c + i) * ldk + d0;
          r[i] = dn == kL ? VecF::load(src) : VecF::load_n(src, dn);
        }
        transpose_lanes(r);
        for (int i = 0; i < dn; ++i) r[i].store(dst + (d0 + i) * kKeyChunk + c);
      }
    }
  }
}

constexpr float kLog2e = 1.44269504088896341f;
constexpr float kNegInf = -std::numeric_limits<float>::infinity();
alignas(64) constexpr float kIota[16] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

// s[i][0, NV·L) = scale · Σ_d q[i][d] · kt[d][0, NV·L) for rows i < R, with
// the lanes of the last vector from `valid` on set to -inf (keys past S_k);
// rmax[i] (one vector per row) takes the lane-wise maximum, starting afresh
// when first_chunk.
template <int R, int NV>
__attribute__((noinline)) void score_tile(const float* q, int64_t ldq, const float* kt, int64_t d, float scale,
                                          float* s, int64_t lds, float* rmax, int valid, bool first_chunk) {
  VecF acc[R][NV];
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i)
#pragma GCC unroll 4
    for (int c = 0; c < NV; ++c) acc[i][c] = VecF::zero();
  for (int64_t dd = 0; dd < d; ++dd) {
    VecF kv[NV];
#pragma GCC unroll 4
    for (int c = 0; c < NV; ++c) kv[c] = VecF::load(kt + dd * kKeyChunk + c * kL);
#pragma GCC unroll 8
    for (int i = 0; i < R; ++i) {
      const VecF qi = VecF::set1(q[i * ldq + dd]);
#pragma GCC unroll 4
      for (int c = 0; c < NV; ++c) acc[i][c] = fmadd(qi, kv[c], acc[i][c]);
    }
  }
  const VecF sc = VecF::set1(scale);
  const VecF lane = VecF::load(kIota), lim = VecF::set1(static_cast<float>(valid)), ninf = VecF::set1(kNegInf);
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i) {
    VecF mx = first_chunk ? ninf : VecF::load(rmax + i * kL);
#pragma GCC unroll 4
    for (int c = 0; c < NV; ++c) {
      VecF x = acc[i][c] * sc;
      if (c == NV - 1) x = select_lt(lane, lim, x, ninf);
      x.store(s + i * lds + c * kL);
      mx = vmax(mx, x);
    }
    mx.store(rmax + i * kL);
  }
}

// o[i][0, CV·L) = (first ? 0 : o[i] · alpha[i]) + Σ_{j<n} p[i][j] · v[j][0, CV·L).
// With kTail the last vector covers only `rem` columns of V (the D_v edge);
// o is padded, so it is always stored whole.
template <int R, int CV, bool kTail>
__attribute__((noinline)) void output_tile(const float* p, int64_t ldp, const float* v, int64_t ldv, int64_t n,
                                           float* o, int64_t ldo, const float* alpha, bool first, int rem) {
  VecF acc[R][CV];
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i) {
    const VecF a = VecF::set1(first ? 0.f : alpha[i]);
#pragma GCC unroll 4
    for (int c = 0; c < CV; ++c) acc[i][c] = first ? VecF::zero() : VecF::load(o + i * ldo + c * kL) * a;
  }
  for (int64_t j = 0; j < n; ++j) {
    VecF vv[CV];
    const float* vr = v + j * ldv;
#pragma GCC unroll 4
    for (int c = 0; c < CV; ++c)
      vv[c] = (kTail && c == CV - 1) ? VecF::load_n(vr + c * kL, rem) : VecF::load(vr + c * kL);
#pragma GCC unroll 8
    for (int i = 0; i < R; ++i) {
      const VecF pi = VecF::set1(p[i * ldp + j]);
#pragma GCC unroll 4
      for (int c = 0; c < CV; ++c) acc[i][c] = fmadd(pi, vv[c], acc[i][c]);
    }
  }
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i)
#pragma GCC unroll 4
    for (int c = 0; c < CV; ++c) acc[i][c].store(o + i * ldo + c * kL);
}

// The online-softmax step on rows [0, R) of a score tile (n_pad = whole
// vectors, lanes past S_k already -inf): m' = max(m, rowmax), alpha =
// 2^(m - m'), P = 2^(S - m') in place, and the row sums kept as one vector
// per row (lsum = lsum · alpha + P), reduced once at the end.
template <int R>
__attribute__((noinline)) void softmax_tile(float* s, int64_t lds, int64_t n_pad, bool first, const float* rmax,
                                            float* m, float* alpha, float* lsum) {
  float diff[R];
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i) {
    const float m_tile = reduce_max(VecF::load(rmax + i * kL));
    const float m_new = first ? m_tile : std::max(m[i], m_tile);
    diff[i] = first ? 0.f : m[i] - m_new;
    m[i] = m_new;
  }
  for (int i = 0; i < R; i += kL) {
    const int cnt = std::min(kL, R - i);
    exp2_nonpos(VecF::load_n(diff + i, cnt)).store_n(alpha + i, cnt);
  }
  for (int i = 0; i < R; ++i) {
    float* si = s + i * lds;
    const VecF mv = VecF::set1(m[i]);
    VecF sum = first ? VecF::zero() : VecF::load(lsum + i * kL) * VecF::set1(alpha[i]);
    for (int64_t j = 0; j < n_pad; j += kL) {
      const VecF e = exp2_nonpos(VecF::load(si + j) - mv);
      e.store(si + j);
      sum = sum + e;
    }
    sum.store(lsum + i * kL);
  }
}

// o[0, R) = (first ? 0 : o · alpha) + p[0, R)[0, n) · v[0, n) over all of
// D_v, in output_tile's column chunks (V rows attention_ld apart).
template <int R>
void accumulate_output(const AttentionParams& pr, const float* p, int64_t ldp, const float* v, int64_t ldv, int64_t n,
                       float* o, int64_t ldo, const float* alpha, bool first) {
  for (int64_t c0 = 0; c0 < pr.d_v; c0 += kDvVecs * kL) {
    const int64_t cols = std::min<int64_t>(kDvVecs * kL, pr.d_v - c0);
    const int cv = static_cast<int>(ceil_div(cols, kL));
    const int rem = static_cast<int>(cols - (cv - 1) * kL);
    with_const<1, kDvVecs>(cv, [&](auto cvc) {
      if (rem == kL) {
        output_tile<R, cvc.value, false>(p, ldp, v + c0, ldv, n, o + c0, ldo, alpha, first, rem);
      } else {
        output_tile<R, cvc.value, true>(p, ldp, v + c0, ldv, n, o + c0, ldo, alpha, first, rem);
      }
    });
  }
}

// y[0, R) = o[0, R) / (the row sums kept as one vector per row); Y rows
// attention_ld apart.
template <int R>
void write_normalised(const AttentionParams& p, const float* o, int64_t ldo, const float* lsum, float* y) {
  const int64_t ldy = attention_ld(p, p.d_v);
  for (int i = 0; i < R; ++i) {
    const VecF inv = VecF::set1(1.f / reduce_add(VecF::load(lsum + i * kL)));
    const float* oi = o + i * ldo;
    float* yi = y + i * ldy;
    int64_t c = 0;
    for (; c + kL <= p.d_v; c += kL) (VecF::load(oi + c) * inv).store(yi + c);
    if (c < p.d_v) (VecF::load(oi + c) * inv).store_n(yi + c, static_cast<int>(p.d_v - c));
  }
}

// Query rows [0, R) of one block: q, y point at the block's first row.
template <int R>
void attend_block(const AttentionParams& p, const float* q, const float* kt, const float* v, int64_t ldv, float* y,
                  const SlotLayout& lay, float* slot) {
  float* s = slot + lay.s;
  float* o = slot + lay.o;
  alignas(64) float rmax[R * kL], lsum[R * kL];
  float m[R] = {}, alpha[R] = {};  // set by the first tile (S_k >= 1)
  const float scale = p.scale * kLog2e;
  for (int64_t t0 = 0; t0 < p.s_k; t0 += kKeyTile) {
    const int64_t n = std::min<int64_t>(kKeyTile, p.s_k - t0);
    for (int64_t c0 = 0; c0 < n; c0 += kKeyChunk) {
      const int64_t keys = std::min<int64_t>(kKeyChunk, n - c0);
      const int nv = static_cast<int>(ceil_div(keys, kL));
      const int valid = static_cast<int>(keys - (nv - 1) * kL);
      const float* panel = kt + ((t0 + c0) / kKeyChunk) * p.d * kKeyChunk;
      with_const<1, kKeyVecs>(nv, [&](auto nvc) {
        score_tile<R, nvc.value>(q, attention_ld(p, p.d), panel, p.d, scale, s + c0, kKeyTile, rmax, valid, c0 == 0);
      });
    }
    const bool first = t0 == 0;
    softmax_tile<R>(s, kKeyTile, ceil_div(n, kL) * kL, first, rmax, m, alpha, lsum);
    accumulate_output<R>(p, s, kKeyTile, v + t0 * ldv, ldv, n, o, lay.ldo, alpha, first);
  }
  write_normalised<R>(p, o, lay.ldo, lsum, y);
}

// Rows [0, R) whose scores are already whole rows (S_k of them, in log2
// units, row stride lds; lanes [S_k, round_up(S_k, L)) set to -inf here): one softmax
// step over the whole row, then P·V and Y, as attend_block does per key tile.
template <int R>
void finish_block(const AttentionParams& p, float* s, int64_t lds, const float* v, float* y, float* o,
                  int64_t ldo) {
  alignas(64) float rmax[R * kL], lsum[R * kL];
  float m[R] = {}, alpha[R] = {};
  const int64_t n_pad = ceil_div(p.s_k, kL) * kL;
#pragma GCC unroll 8
  for (int i = 0; i < R; ++i) {
    std::fill(s + i * lds + p.s_k, s + i * lds + n_pad, kNegInf);  // keys past S_k weigh 0
    VecF mx = VecF::set1(kNegInf);
    for (int64_t j = 0; j < n_pad; j += kL) mx = vmax(mx, VecF::load(s + i * lds + j));
    mx.store(rmax + i * kL);
  }
  softmax_tile<R>(s, lds, n_pad, true, rmax, m, alpha, lsum);
  accumulate_output<R>(p, s, lds, v, attention_ld(p, p.d_v), p.s_k, o, ldo, alpha, true);
  write_normalised<R>(p, o, ldo, lsum, y);
}

void attention_finish_rows(const AttentionParams& p, float* s, int64_t lds, int64_t rows, const float* v, float* y,
                           float* o) {
  const int64_t ldo = ceil_div(p.d_v, kL) * kL;
  for (int64_t i0 = 0; i0 < rows; i0 += kRows) {
    const int rv = static_cast<int>(std::min<int64_t>(kRows, rows - i0));
    with_const<1, kRows>(rv, [&](auto r) {
      finish_block<r.value>(p, s + i0 * lds, lds, v, y + i0 * attention_ld(p, p.d_v), o, ldo);
    });
  }
}

void attention_range(const AttentionParams& p, const float* q, const float* k, const float* v, float* y,
                     int64_t item_begin, int64_t item_end, float* slot) {
  const SlotLayout lay = slot_layout(p);
  const int64_t blocks = ceil_div(p.s_q, kRows);
  int64_t packed = -1;  // the batch·head whose Kᵀ is in the slot
  for (int64_t it = item_begin; it < item_end; ++it) {
    const int64_t b = it / blocks, i0 = (it % blocks) * kRows;
    if (b != packed) {
      pack_kt(p, k + attention_base(p, b, p.s_k, p.d), slot + lay.kt);
      if (p.heads > 1) {
        const float* src = v + attention_base(p, b, p.s_k, p.d_v);
        const int64_t ld_src = attention_ld(p, p.d_v);
        for (int64_t j = 0; j < p.s_k; ++j)
          std::copy(src + j * ld_src, src + j * ld_src + p.d_v, slot + lay.v + j * p.d_v);
      }
      packed = b;
    }
    const int rv = static_cast<int>(std::min<int64_t>(kRows, p.s_q - i0));
    const float* qb = q + attention_base(p, b, p.s_q, p.d) + i0 * attention_ld(p, p.d);
    const float* vb = p.heads > 1 ? slot + lay.v : v + attention_base(p, b, p.s_k, p.d_v);
    const int64_t ldv = p.heads > 1 ? p.d_v : attention_ld(p, p.d_v);
    float* yb = y + attention_base(p, b, p.s_q, p.d_v) + i0 * attention_ld(p, p.d_v);
    with_const<1, kRows>(rv, [&](auto r) { attend_block<r.value>(p, qb, slot + lay.kt, vb, ldv, yb, lay, slot); });
  }
}

}  // namespace
}  // namespace synet
