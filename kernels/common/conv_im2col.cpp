#include "common/conv_im2col.h"

#include <algorithm>
#include <cstring>

namespace synet {

namespace {

// Writes `len` outputs of one (c, kh, kw) row starting at output column ox0
// of output row oy: d[t] = x[iy][ix0 + t*stride] or 0 outside the image.
void gather_segment(const float* plane, int64_t in_h, int64_t in_w, int64_t iy, int64_t ix0, int64_t stride,
                    int64_t len, float* d) {
  if (iy < 0 || iy >= in_h) {
    std::memset(d, 0, static_cast<size_t>(len) * sizeof(float));
    return;
  }
  const float* row = plane + iy * in_w;
  // Columns t with 0 <= ix0 + t*stride < in_w form one run [t0, t1).
  int64_t t0 = 0;
  if (ix0 < 0) t0 = std::min(len, (-ix0 + stride - 1) / stride);
  int64_t t1 = len;
  if (ix0 + (len - 1) * stride >= in_w) t1 = std::max(t0, ix0 >= in_w ? 0 : (in_w - 1 - ix0) / stride + 1);
  for (int64_t t = 0; t < t0; ++t) d[t] = 0.f;
  if (stride == 1) {
    if (t1 > t0) std::memcpy(d + t0, row + ix0 + t0, static_cast<size_t>(t1 - t0) * sizeof(float));
  } else {
    for (int64_t t = t0; t < t1; ++t) d[t] = row[ix0 + t * stride];
  }
  for (int64_t t = t1; t < len; ++t) d[t] = 0.f;
}

}  // namespace

void im2col_pack_panel(const void* source, int64_t col0, int64_t k0, int64_t kc, int nr, float* dst) {
  const Im2colSource& s = *static_cast<const Im2colSource*>(source);
  const ConvParams& p = *s.p;
  const int64_t khw = p.kernel_h * p.kernel_w;
  const int64_t n_total = p.out_h * p.out_w;
  const int64_t plane = p.in_h * p.in_w;
  for (int64_t r = 0; r < kc; ++r) {
    const int64_t k = k0 + r;
    const int64_t c = k / khw, kh = (k % khw) / p.kernel_w, kw = k % p.kernel_w;
    const float* xc = s.x + c * plane;
    float* d = dst + r * nr;
    int64_t n = col0;
    int64_t j = 0;
    int64_t oy = n / p.out_w, ox = n % p.out_w;
    while (j < nr) {
      if (n >= n_total) {
        std::memset(d + j, 0, static_cast<size_t>(nr - j) * sizeof(float));
        break;
      }
      const int64_t seg = std::min<int64_t>(nr - j, p.out_w - ox);
      const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
      const int64_t ix0 = ox * p.stride_w - p.pad_left + kw * p.dilation_w;
      gather_segment(xc, p.in_h, p.in_w, iy, ix0, p.stride_w, seg, d + j);
      j += seg;
      n += seg;
      ox = 0;
      ++oy;
    }
  }
}

}  // namespace synet
