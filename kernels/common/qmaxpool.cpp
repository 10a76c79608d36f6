#include "common/qmaxpool.h"

#include <algorithm>
#include <cstring>

#include "common/qconv_im2col.h"
#include "thread_pool.h"

namespace synet {

namespace {

size_t round64(int64_t n) { return static_cast<size_t>((n + 63) / 64 * 64); }
// Per thread: the column maxima of one output row's input rows, and one tap's
// samples of them.
size_t slot_bytes(const PoolParams& p) { return round64(p.in_w) + round64(p.out_w); }

// d[j] = max(d[j], s[j]); restrict so that the compiler vectorises it
// (byte max is one instruction on SSE2 and NEON).
void max_into(uint8_t* __restrict d, const uint8_t* __restrict s, int64_t n) {
  for (int64_t j = 0; j < n; ++j) d[j] = d[j] > s[j] ? d[j] : s[j];
}

void pool_row(const PoolParams& p, const uint8_t* xp, int64_t oh, uint8_t* col_max, uint8_t* tap, uint8_t* out) {
  std::memset(col_max, 0, static_cast<size_t>(p.in_w));
  for (int64_t kh = 0; kh < p.kernel_h; ++kh) {
    const int64_t ih = oh * p.stride_h - p.pad_top + kh * p.dilation_h;
    if (ih < 0 || ih >= p.in_h) continue;
    max_into(col_max, xp + ih * p.in_w, p.in_w);
  }
  // Tap kw of output ow reads column ow * stride + kw * dilation - pad_left:
  // for each tap, the outputs whose column is inside the row take a
  // contiguous run of its samples (every stride-th column).
  std::memset(out, 0, static_cast<size_t>(p.out_w));
  for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
    const int64_t off = kw * p.dilation_w - p.pad_left;
    const int64_t lo = off >= 0 ? 0 : (-off + p.stride_w - 1) / p.stride_w;
    const int64_t hi = std::min(p.out_w, off >= p.in_w ? 0 : (p.in_w - 1 - off) / p.stride_w + 1);
    if (hi <= lo) continue;
    const uint8_t* src = col_max + lo * p.stride_w + off;
    const uint8_t* samples = src;
    if (p.stride_w == 2) {
      qcopy_stride2(tap, src, 0, hi - lo, p.in_w - (lo * p.stride_w + off));
      samples = tap;
    } else if (p.stride_w != 1) {
      for (int64_t t = 0; t < hi - lo; ++t) tap[t] = src[t * p.stride_w];
      samples = tap;
    }
    max_into(out + lo, samples, hi - lo);
  }
}

}  // namespace

size_t qmaxpool2d_scratch_bytes(const PoolParams& p, int threads) {
  return slot_bytes(p) * static_cast<size_t>(std::max(1, threads));
}

void qmaxpool2d_u8(const PoolParams& p, const uint8_t* x, uint8_t* y, void* scratch, int threads, ThreadPool* pool) {
  const int64_t rows = p.planes * p.out_h;
  const int t_count = std::max(1, std::min(threads, pool != nullptr ? pool->num_threads() : 1));
  parallel_for(pool, t_count, [&](int64_t t0, int64_t t1) {
    for (int64_t t = t0; t < t1; ++t) {
      auto* col_max = static_cast<uint8_t*>(scratch) + static_cast<size_t>(t) * slot_bytes(p);
      uint8_t* tap = col_max + round64(p.in_w);
      for (int64_t r = rows * t / t_count; r < rows * (t + 1) / t_count; ++r) {
        const int64_t plane = r / p.out_h, oh = r % p.out_h;
        pool_row(p, x + plane * p.in_h * p.in_w, oh, col_max, tap, y + plane * p.out_h * p.out_w + oh * p.out_w);
      }
    }
  });
}

}  // namespace synet
