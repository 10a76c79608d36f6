#include "common/qconv_s2d.h"

#include <cstring>

#include "common/qconv_im2col.h"
#include "thread_pool.h"

namespace synet {

namespace {

int64_t half_up(int64_t v) { return (v + 1) / 2; }
// floor(a / 2) for negative a too.
int64_t floor_half(int64_t a) { return a >= 0 ? a / 2 : -((-a + 1) / 2); }

}  // namespace

bool qconv_s2d_eligible(const ConvParams& p) {
  const int64_t k = p.kernel_h, r = k / 2;
  return p.stride_h == 2 && p.stride_w == 2 && p.dilation_h == 1 && p.dilation_w == 1 && p.group == 1 &&
         p.kernel_w == k && k % 2 == 1 && k >= 5 && p.pad_top == r && p.pad_left == r && p.in_c >= 1 &&
         p.in_c <= 4 && p.out_h == half_up(p.in_h) && p.out_w == half_up(p.in_w);
}

ConvParams qconv_s2d_params(const ConvParams& p) {
  const int64_t r = p.kernel_h / 2, a_min = floor_half(-r), a_max = floor_half(r);
  ConvParams q = p;
  q.batch = 1;
  q.in_c = 4 * p.in_c;
  q.in_h = half_up(p.in_h);
  q.in_w = half_up(p.in_w);
  q.kernel_h = q.kernel_w = a_max - a_min + 1;
  q.stride_h = q.stride_w = 1;
  q.pad_top = q.pad_left = -a_min;
  q.out_h = q.in_h;
  q.out_w = q.in_w;
  return q;
}

std::vector<int8_t> qconv_s2d_weights(const ConvParams& p, const int8_t* w) {
  const ConvParams q = qconv_s2d_params(p);
  const int64_t k = p.kernel_h, r = k / 2, kq = q.kernel_h, a_min = -q.pad_top;
  std::vector<int8_t> out(static_cast<size_t>(p.out_c * q.in_c * kq * kq), 0);
  for (int64_t o = 0; o < p.out_c; ++o)
    for (int64_t c = 0; c < p.in_c; ++c)
      for (int64_t ky = 0; ky < k; ++ky)
        for (int64_t kx = 0; kx < k; ++kx) {
          // X row 2y + ky - r = 2 (y + a) + py.
          const int64_t a = floor_half(ky - r), py = ky - r - 2 * a;
          const int64_t b = floor_half(kx - r), px = kx - r - 2 * b;
          const int64_t cq = c * 4 + py * 2 + px;
          out[static_cast<size_t>(((o * q.in_c + cq) * kq + (a - a_min)) * kq + (b - a_min))] =
              w[((o * p.in_c + c) * k + ky) * k + kx];
        }
  return out;
}

size_t qconv_s2d_bytes(const ConvParams& p) {
  return static_cast<size_t>(4 * p.in_c * half_up(p.in_h) * half_up(p.in_w));
}

void qconv_s2d_input(const ConvParams& p, const uint8_t* x, uint8_t zero_point, uint8_t* dst, ThreadPool* pool) {
  const int64_t h2 = half_up(p.in_h), w2 = half_up(p.in_w);
  // One task per (channel, row parity, column parity, output row).
  const int64_t rows = 4 * p.in_c * h2;
  parallel_for(pool, rows, [&](int64_t begin, int64_t end) {
    for (int64_t t = begin; t < end; ++t) {
      const int64_t plane = t / h2, yy = t % h2;  // plane = c * 4 + py * 2 + px
      const int64_t c = plane / 4, py = (plane / 2) % 2, px = plane % 2;
      uint8_t* d = dst + t * w2;
      const int64_t row = 2 * yy + py;
      if (row >= p.in_h) {
        std::memset(d, zero_point, static_cast<size_t>(w2));
        continue;
      }
      const uint8_t* s = x + (c * p.in_h + row) * p.in_w + px;
      const int64_t n = (p.in_w - px + 1) / 2;  // columns 2X + px inside the row
      qcopy_stride2(d, s, 0, n, p.in_w - px);
      if (n < w2) std::memset(d + n, zero_point, static_cast<size_t>(w2 - n));
    }
  });
}

}  // namespace synet
