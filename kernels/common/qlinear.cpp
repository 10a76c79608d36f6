#include "common/qlinear.h"

#include <algorithm>
#include <cstring>

#include "thread_pool.h"

namespace synet {

namespace {

int64_t ceil_div(int64_t a, int64_t b) { return (a + b - 1) / b; }
size_t bytes_64(int64_t n) { return static_cast<size_t>(ceil_div(n, 64) * 64); }
int a_elem_bytes(const QgemmUkernel& uk) { return uk.a_layout == QgemmALayout::kS16x4 ? 2 : 1; }

size_t a_block_bytes(const QgemmPlan& p) { return bytes_64(p.mc * p.kc * a_elem_bytes(p.uk)); }
size_t tile_bytes(const QgemmPlan& p) { return bytes_64(static_cast<int64_t>(p.uk.mr) * p.uk.nr * 4); }
size_t slot_bytes(const QgemmPlan& p) { return a_block_bytes(p) + tile_bytes(p); }
size_t acc_bytes(const QgemmPlan& p) {
  return bytes_64(ceil_div(p.m, p.uk.mr) * ceil_div(p.n, p.uk.nr) * p.uk.mr * p.uk.nr * 4);
}

// Tokens [row0, row0 + panels*MR) x k [k0, k0+kc) of X into MR-token panels
// (`panel_elems` apart) of the micro-kernel's A layout; zero past the edges.
void pack_a_block(const QgemmPlan& plan, const uint8_t* x, int64_t ldx, int64_t row0, int64_t panels, int64_t k0,
                  int64_t kc, int64_t panel_elems, std::byte* dst) {
  const int mr = plan.uk.mr;
  const int64_t groups = ceil_div(kc, 4);
  const uint8_t xr = plan.uk.b_xor;
  const bool s16 = plan.uk.a_layout == QgemmALayout::kS16x4;
  constexpr int kS16Order[4] = {0, 2, 1, 3};  // (x0, x2, x1, x3), as the weights of ref/qgemm_ref.h
  for (int64_t p = 0; p < panels; ++p)
    for (int i = 0; i < mr; ++i) {
      const int64_t t = row0 + p * mr + i;
      const uint8_t* src = t < plan.m ? x + t * ldx + k0 : nullptr;
      for (int64_t g = 0; g < groups; ++g) {
        uint8_t v[4] = {0, 0, 0, 0};
        if (src != nullptr) {
          if (4 * g + 4 <= kc) {
            std::memcpy(v, src + 4 * g, 4);
            for (uint8_t& b : v) b ^= xr;
          } else {
            for (int q = 0; 4 * g + q < kc; ++q) v[q] = src[4 * g + q] ^ xr;
          }
        }
        const int64_t e = p * panel_elems + (g * mr + i) * 4;
        if (s16) {
          auto* d = reinterpret_cast<int16_t*>(dst) + e;
          for (int q = 0; q < 4; ++q) d[q] = v[kS16Order[q]];
        } else {
          std::memcpy(reinterpret_cast<uint8_t*>(dst) + e, v, 4);
        }
      }
    }
}

void compute_range(const QgemmPlan& plan, const QlinearWeightsView& w, const uint8_t* x, int64_t ldx,
                   const QgemmEpilogue& ep, std::byte* slot, int32_t* acc, int64_t p0, int64_t p1, int64_t q0,
                   int64_t q1) {
  const int mr = plan.uk.mr, nr = plan.uk.nr;
  const int64_t m_panels = ceil_div(plan.m, mr);
  const int64_t mc_panels = plan.mc / mr;
  const int64_t panel_elems = plan.kc * mr;  // one A panel of a K block
  const int esize = a_elem_bytes(plan.uk);
  std::byte* a_block = slot;
  auto* own_tile = reinterpret_cast<int32_t*>(slot + a_block_bytes(plan));
  const bool split = plan.split_k();
  for (int64_t k0 = 0; k0 < plan.k; k0 += plan.kc) {
    const int64_t kc = std::min(plan.kc, plan.k - k0);
    const bool first = k0 == 0, last = k0 + kc == plan.k;
    for (int64_t pm0 = p0; pm0 < p1; pm0 += mc_panels) {
      const int64_t pm1 = std::min(p1, pm0 + mc_panels);
      pack_a_block(plan, x, ldx, pm0 * mr, pm1 - pm0, k0, kc, panel_elems, a_block);
      for (int64_t q = q0; q < q1; ++q) {
        const auto* b = reinterpret_cast<const uint8_t*>(w.packed) + (q * plan.k4 + k0 / 4) * nr * 4;
        const int n_valid = static_cast<int>(std::min<int64_t>(nr, plan.n - q * nr));
        for (int64_t p = pm0; p < pm1; ++p) {
          int32_t* tile = split ? acc + (q * m_panels + p) * mr * nr : own_tile;
          const std::byte* a_p = a_block + (p - pm0) * panel_elems * esize;
          plan.uk.fn_linear(ceil_div(kc, 4), a_p, b, tile, !first, a_p);
          if (last) {
            const int m_valid = static_cast<int>(std::min<int64_t>(mr, plan.m - p * mr));
            plan.uk.epilogue_linear(tile, nr, w.col_offset + q * nr, p * mr, q * nr, m_valid, n_valid, ep);
          }
        }
      }
    }
  }
}

}  // namespace

QgemmPlan qlinear_plan(IsaLevel isa, const CpuFeatures* cpu, int64_t tokens, int64_t features, int64_t k,
                       int num_threads, bool allow_dot) {
  return qgemm_plan(isa, cpu, tokens, features, k, num_threads, allow_dot);
}

size_t qlinear_packed_bytes(const QgemmPlan& plan) {
  const int64_t panels = ceil_div(plan.n, plan.uk.nr);
  return bytes_64(panels * plan.k4 * plan.uk.nr * 4) + bytes_64(panels * plan.uk.nr * 4);
}

QlinearWeightsView qlinear_pack_weights_into(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t x_zp,
                                             bool trans_w, void* dst) {
  const int nr = plan.uk.nr;
  const int64_t panels = ceil_div(plan.n, nr);
  auto* d = static_cast<int8_t*>(dst);
  auto* col_offset = reinterpret_cast<int32_t*>(static_cast<std::byte*>(dst) + bytes_64(panels * plan.k4 * nr * 4));
  auto at = [&](int64_t f, int64_t kk) -> int8_t {
    if (f >= plan.n || kk >= plan.k) return 0;
    return trans_w ? w[kk * ldw + f] : w[f * ldw + kk];
  };
  // A feature's 4-k groups are 4 contiguous bytes of its row of W (when W is
  // [F, K]), so those rows go in as 4-byte words, a row at a time: attention
  // packs K this way per run, once per head.
  const int64_t whole_groups = trans_w ? 0 : plan.k / 4;
  for (int64_t q = 0; q < panels; ++q)
    for (int j = 0; j < nr; ++j) {
      const int64_t f = q * nr + j;
      int8_t* col = d + (q * plan.k4 * nr + j) * 4;  // group g at col + g * nr * 4
      int64_t g = 0;
      if (f < plan.n)
        for (; g < whole_groups; ++g) std::memcpy(col + g * nr * 4, w + f * ldw + 4 * g, 4);
      for (; g < plan.k4; ++g)
        for (int t = 0; t < 4; ++t) col[g * nr * 4 + t] = at(f, 4 * g + t);
    }
  // sum_k (X - zx) W = sum_k (X ^ xor) W + (a_bias - zx) sum_k W, a_bias = 128 when X is shifted.
  const int32_t a_bias = plan.uk.b_xor == 0x80 ? 128 : 0;
  for (int64_t f = 0; f < panels * nr; ++f) {
    int32_t sum = 0;
    if (!trans_w && f < plan.n) {
      for (int64_t kk = 0; kk < plan.k; ++kk) sum += w[f * ldw + kk];
    } else {
      for (int64_t kk = 0; kk < plan.k; ++kk) sum += at(f, kk);
    }
    col_offset[f] = (a_bias - x_zp) * sum;
  }
  return {static_cast<const std::byte*>(dst), col_offset};
}

QlinearWeights qlinear_pack_weights(const QgemmPlan& plan, const int8_t* w, int64_t ldw, int32_t x_zp, bool trans_w) {
  QlinearWeights out;
  out.storage = AlignedBytes(qlinear_packed_bytes(plan));
  out.view = qlinear_pack_weights_into(plan, w, ldw, x_zp, trans_w, out.storage.data());
  return out;
}

size_t qlinear_scratch_bytes(const QgemmPlan& plan) {
  return (plan.split_k() ? acc_bytes(plan) : 0) + static_cast<size_t>(plan.threads) * slot_bytes(plan);
}

void qlinear_run(const QgemmPlan& plan, const QlinearWeightsView& w, const uint8_t* x, int64_t ldx,
                 const QgemmEpilogue& ep, void* scratch, ThreadPool* pool) {
  if (plan.m <= 0 || plan.n <= 0) return;
  if (plan.k <= 0) {
    const int32_t zero[1] = {0};
    for (int64_t i = 0; i < plan.m; ++i)
      for (int64_t j = 0; j < plan.n; ++j) qgemm_tile_epilogue_cols_ref(zero, 0, zero, i, j, 1, 1, ep);
    return;
  }
  const int64_t m_panels = ceil_div(plan.m, plan.uk.mr), n_panels = ceil_div(plan.n, plan.uk.nr);
  const int pool_threads = pool != nullptr ? pool->num_threads() : 1;
  const int64_t t_count = std::max(1, std::min(plan.threads, pool_threads));
  const bool split_m = m_panels >= t_count || m_panels >= n_panels;
  auto* base = static_cast<std::byte*>(scratch);
  int32_t* acc = plan.split_k() ? reinterpret_cast<int32_t*>(base) : nullptr;
  std::byte* slots = base + (plan.split_k() ? acc_bytes(plan) : 0);
  const size_t slot = slot_bytes(plan);
  parallel_for(pool, t_count, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      std::byte* s = slots + static_cast<size_t>(t) * slot;
      if (split_m) {
        compute_range(plan, w, x, ldx, ep, s, acc, m_panels * t / t_count, m_panels * (t + 1) / t_count, 0,
                      n_panels);
      } else {
        compute_range(plan, w, x, ldx, ep, s, acc, 0, m_panels, n_panels * t / t_count, n_panels * (t + 1) / t_count);
      }
    }
  });
}

}  // namespace synet
