#include "common/vecops_run.h"

#include <algorithm>
#include <cstring>
#include <limits>

#include "thread_pool.h"

namespace synet {

namespace {

// Below this many elements per chunk a worker's wake-up costs more than it saves.
constexpr int64_t kCheapGrain = 32768;  // add, relu, copy-like: ~1 ns per 16 floats
constexpr int64_t kCostlyGrain = 4096;  // exp / erf / row statistics

int pool_threads(ThreadPool* pool) { return pool != nullptr ? pool->num_threads() : 1; }

int64_t chunk_count(ThreadPool* pool, int64_t units, int64_t work, int64_t grain, int64_t max_chunks) {
  const int64_t by_work = std::max<int64_t>(1, work / grain);
  return std::max<int64_t>(1, std::min({static_cast<int64_t>(pool_threads(pool)), units, by_work, max_chunks}));
}

// f(r0, r1, chunk) over `rows` rows of `row_work` elements each.
template <class F>
void split_rows(ThreadPool* pool, int64_t rows, int64_t row_work, int64_t grain, F&& f,
                int64_t max_chunks = std::numeric_limits<int64_t>::max()) {
  if (rows <= 0) return;
  const int64_t chunks = chunk_count(pool, rows, rows * std::max<int64_t>(row_work, 1), grain, max_chunks);
  parallel_for(pool, chunks, [&](int64_t begin, int64_t end) {
    for (int64_t c = begin; c < end; ++c) f(rows * c / chunks, rows * (c + 1) / chunks, c);
  });
}

// f(offset, count) over [0, n) in 64-element aligned blocks.
template <class F>
void split_flat(ThreadPool* pool, int64_t n, int64_t grain, F&& f) {
  constexpr int64_t kAlign = 64;
  const int64_t blocks = (n + kAlign - 1) / kAlign;
  split_rows(pool, blocks, kAlign, grain, [&](int64_t b0, int64_t b1, int64_t) {
    const int64_t lo = b0 * kAlign, hi = std::min(n, b1 * kAlign);
    if (hi > lo) f(lo, hi - lo);
  });
}

}  // namespace

void layernorm_f32_vec(const VecOps& k, const LayerNormParams& p, const float* x, const float* scale,
                       const float* bias, float* y, ThreadPool* pool) {
  split_rows(pool, p.rows, p.norm, kCostlyGrain,
             [&](int64_t r0, int64_t r1, int64_t) { k.layernorm_rows(p, x, scale, bias, y, r0, r1); });
}

void softmax_f32_vec(const VecOps& k, const SoftmaxParams& p, const float* x, float* y, ThreadPool* pool) {
  split_rows(pool, p.outer, p.dim, kCostlyGrain,
             [&](int64_t r0, int64_t r1, int64_t) { k.softmax_rows(x, y, p.dim, r0, r1); });
}

void gelu_f32_vec(const VecOps& k, const float* x, float* y, int64_t n, ThreadPool* pool) {
  split_flat(pool, n, kCostlyGrain, [&](int64_t o, int64_t c) { k.gelu(x + o, y + o, c); });
}

void unary_f32_vec(const VecOps& k, ref::UnaryOp op, const ref::UnaryParams& p, const float* x, float* y,
                   int64_t n, ThreadPool* pool) {
  const bool costly = op == ref::UnaryOp::kSigmoid || op == ref::UnaryOp::kTanh || op == ref::UnaryOp::kErf;
  split_flat(pool, n, costly ? kCostlyGrain : kCheapGrain,
             [&](int64_t o, int64_t c) { k.unary(op, p, x + o, y + o, c); });
}

void clip_f32_vec(const VecOps& k, const float* x, float* y, int64_t n, float lo, float hi, ThreadPool* pool) {
  split_flat(pool, n, kCheapGrain, [&](int64_t o, int64_t c) { k.clip(x + o, y + o, c, lo, hi); });
}

void quantize_u8_vec(const VecOps& k, const float* x, uint8_t* q, int64_t n, float scale, int32_t zero_point,
                     ThreadPool* pool) {
  split_flat(pool, n, kCheapGrain, [&](int64_t o, int64_t c) { k.quantize_u8(x + o, q + o, c, scale, zero_point); });
}
void quantize_s8_vec(const VecOps& k, const float* x, int8_t* q, int64_t n, float scale, int32_t zero_point,
                     ThreadPool* pool) {
  split_flat(pool, n, kCheapGrain, [&](int64_t o, int64_t c) { k.quantize_s8(x + o, q + o, c, scale, zero_point); });
}
void dequantize_u8_vec(const VecOps& k, const uint8_t* q, float* x, int64_t n, float scale, int32_t zero_point,
                       ThreadPool* pool) {
  split_flat(pool, n, kCheapGrain, [&](int64_t o, int64_t c) { k.dequantize_u8(q + o, x + o, c, scale, zero_point); });
}
void dequantize_s8_vec(const VecOps& k, const int8_t* q, float* x, int64_t n, float scale, int32_t zero_point,
                       ThreadPool* pool) {
  split_flat(pool, n, kCheapGrain, [&](int64_t o, int64_t c) { k.dequantize_s8(q + o, x + o, c, scale, zero_point); });
}

void binary_f32_vec(const VecOps& k, ref::BinaryOp op, const ref::BroadcastPlan& plan, const float* a,
                    const float* b, float* y, ThreadPool* pool) {
  // broadcast_for_each already splits by rows (and long rows into chunks)
  // and stays inline below 32768 elements; each run is one vector call.
  const size_t inner = static_cast<size_t>(plan.rank - 1);
  const int64_t sa = plan.strides[0][inner], sb = plan.strides[1][inner];
  ref::broadcast_for_each(plan, pool, [&](int64_t o, const int64_t* offs, int64_t n) {
    k.binary(op, a + offs[0], sa, b + offs[1], sb, y + o, n);
  });
}

void global_avgpool_f32_vec(const VecOps& k, const float* x, float* y, int64_t outer, int64_t inner,
                            ThreadPool* pool) {
  split_rows(pool, outer, inner, kCheapGrain, [&](int64_t r0, int64_t r1, int64_t) {
    for (int64_t i = r0; i < r1; ++i) y[i] = inner > 0 ? k.sum(x + i * inner, inner) / static_cast<float>(inner) : 0.f;
  });
}

void maxpool2d_f32_vec(const VecOps& k, const PoolParams& p, const float* x, float* y, ThreadPool* pool) {
  split_rows(pool, p.planes * p.out_h, p.out_w * p.kernel_h * p.kernel_w, kCheapGrain,
             [&](int64_t r0, int64_t r1, int64_t) { k.maxpool_rows(p, x, y, r0, r1); });
}

void avgpool2d_f32_vec(const VecOps& k, const PoolParams& p, const float* x, float* y, ThreadPool* pool) {
  split_rows(pool, p.planes * p.out_h, p.out_w * p.kernel_h * p.kernel_w, kCheapGrain,
             [&](int64_t r0, int64_t r1, int64_t) { k.avgpool_rows(p, x, y, r0, r1); });
}

bool make_resize_columns(const ResizeAxisTable& cols, int64_t in_w, ResizeColumns* out) {
  if (in_w > std::numeric_limits<int32_t>::max()) return false;
  out->c0.assign(cols.i0.begin(), cols.i0.end());
  out->c1.assign(cols.i1.begin(), cols.i1.end());
  out->lx = cols.w1;
  return true;
}

size_t resize_slot_floats(const ResizeParams& p) {
  if (p.mode != ResizeMode::kLinear) return 0;
  const size_t row = (static_cast<size_t>(p.out_w) + 15) / 16 * 16;  // keeps slots 64-byte aligned
  return 2 * row;
}

namespace {

// Two horizontally interpolated source rows, keyed by plane * in_h + row.
struct RowCache {
  float* buf[2];
  int64_t key[2] = {-1, -1};
  // The row for `key`, computing it into the buffer that is not `keep`.
  template <class Fill>
  float* get(int64_t want, const float* keep, Fill fill) {
    for (int i = 0; i < 2; ++i)
      if (key[i] == want) return buf[i];
    const int victim = buf[0] == keep ? 1 : 0;
    fill(want, buf[victim]);
    key[victim] = want;
    return buf[victim];
  }
  const float* find(int64_t want) const {
    for (int i = 0; i < 2; ++i)
      if (key[i] == want) return buf[i];
    return nullptr;
  }
};

}  // namespace

void resize2d_f32_vec(const VecOps& k, const ResizeParams& p, const ResizeColumns& cols, const float* x, float* y,
                      float* scratch, int slots, ThreadPool* pool) {
  const int64_t rows = p.planes * p.out_h;
  const int64_t plane_in = p.in_h * p.in_w;
  if (p.mode == ResizeMode::kNearest) {
    split_rows(pool, rows, p.out_w, kCheapGrain, [&](int64_t r0, int64_t r1, int64_t) {
      for (int64_t r = r0; r < r1; ++r) {
        const int64_t plane = r / p.out_h, oh = r % p.out_h;
        float* yr = y + r * p.out_w;
        const int64_t src = p.rows->i0[static_cast<size_t>(oh)];
        // Upsampling repeats source rows: copy the row just written.
        if (r > r0 && oh > 0 && p.rows->i0[static_cast<size_t>(oh - 1)] == src) {
          std::memcpy(yr, yr - p.out_w, static_cast<size_t>(p.out_w) * sizeof(float));
          continue;
        }
        k.resize_gather(x + plane * plane_in + src * p.in_w, cols.c0.data(), yr, p.out_w);
      }
    });
    return;
  }
  const size_t slot = resize_slot_floats(p);
  split_rows(
      pool, rows, 3 * p.out_w, kCheapGrain,
      [&](int64_t r0, int64_t r1, int64_t c) {
        RowCache cache;
        cache.buf[0] = scratch + static_cast<size_t>(c) * slot;
        cache.buf[1] = cache.buf[0] + slot / 2;
        auto fill = [&](int64_t key, float* dst) {
          const int64_t plane = key / p.in_h, row = key % p.in_h;
          k.resize_hlerp(x + plane * plane_in + row * p.in_w, cols.c0.data(), cols.c1.data(), cols.lx.data(), dst,
                         p.out_w);
        };
        for (int64_t r = r0; r < r1; ++r) {
          const int64_t plane = r / p.out_h;
          const auto oh = static_cast<size_t>(r % p.out_h);
          const int64_t k0 = plane * p.in_h + p.rows->i0[oh], k1 = plane * p.in_h + p.rows->i1[oh];
          const float* top = cache.get(k0, cache.find(k1), fill);
          const float* bot = cache.get(k1, top, fill);
          k.resize_vlerp(top, bot, p.rows->w1[oh], y + r * p.out_w, p.out_w);
        }
      },
      std::max(1, slots));
}

}  // namespace synet
