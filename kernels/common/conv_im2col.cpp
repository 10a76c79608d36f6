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

namespace {

// Deals one row of `len` pixels out to the panels, MR floats each (MR a
// compile-time constant, so each copy is a vector move, not a memcpy call).
template <int MR>
void deal_row(const float* src, int64_t len, int64_t panel_stride, float* d) {
  int64_t j = 0;
  for (; j + MR <= len; j += MR, d += panel_stride)
    for (int t = 0; t < MR; ++t) d[t] = src[j + t];
  if (j < len) {
    const int rest = static_cast<int>(len - j);
    for (int t = 0; t < rest; ++t) d[t] = src[j + t];
    for (int t = rest; t < MR; ++t) d[t] = 0.f;
  }
}

// Row (c, kh, kw) of im2col over all pixels, for maps small enough to take
// in one piece. The in-image column range of an output row depends only on
// kw, so it is found once per row of B, not once per output row as the
// general segment gatherer does (that overhead dominates 7x7 and 14x14 maps).
void im2col_full_row(const ConvParams& p, const float* xc, int64_t kh, int64_t kw, float* d) {
  const int64_t ow = p.out_w, sw = p.stride_w;
  const int64_t ix0 = kw * p.dilation_w - p.pad_left;
  const int64_t t0 = std::min(ow, ix0 < 0 ? (-ix0 + sw - 1) / sw : 0);
  const int64_t t1 = std::max(t0, std::min(ow, ix0 >= p.in_w ? 0 : (p.in_w - 1 - ix0) / sw + 1));
  for (int64_t oy = 0; oy < p.out_h; ++oy, d += ow) {
    const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
    if (iy < 0 || iy >= p.in_h) {
      for (int64_t t = 0; t < ow; ++t) d[t] = 0.f;
      continue;
    }
    const float* src = xc + iy * p.in_w + ix0;
    for (int64_t t = 0; t < t0; ++t) d[t] = 0.f;
    if (sw == 1) {
      for (int64_t t = t0; t < t1; ++t) d[t] = src[t];
    } else {
      for (int64_t t = t0; t < t1; ++t) d[t] = src[t * sw];
    }
    for (int64_t t = t1; t < ow; ++t) d[t] = 0.f;
  }
}

void deal_row_any(int mr, const float* src, int64_t len, int64_t panel_stride, float* d) {
  switch (mr) {
    case 4: deal_row<4>(src, len, panel_stride, d); return;
    case 6: deal_row<6>(src, len, panel_stride, d); return;
    case 8: deal_row<8>(src, len, panel_stride, d); return;
    case 12: deal_row<12>(src, len, panel_stride, d); return;
    default: break;
  }
  int64_t j = 0;
  for (; j < len; j += mr, d += panel_stride)
    for (int t = 0; t < mr; ++t) d[t] = j + t < len ? src[j + t] : 0.f;
}

}  // namespace

void im2col_pack_a(const Im2colSource& s, int mr, int64_t k0, int64_t k1, float* dst) {
  const ConvParams& p = *s.p;
  const int64_t pixels = p.out_h * p.out_w;
  const int64_t k_total = p.in_c / p.group * p.kernel_h * p.kernel_w;
  const int64_t panel_stride = k_total * mr;
  const bool pointwise = conv_is_pointwise(p);
  // One im2col row at a time, in chunks that stay in L1, then dealt out to
  // the panels MR floats at a time.
  constexpr int64_t kChunk = 960;  // a multiple of every MR (4, 6, 8, 12)
  float row[kChunk];
  for (int64_t k = k0; k < k1; ++k) {
    for (int64_t n0 = 0; n0 < pixels; n0 += kChunk) {
      const int64_t len = std::min(kChunk, pixels - n0);
      const float* src = row;
      if (pointwise) {
        src = s.x + k * pixels + n0;
      } else if (len == pixels) {
        const int64_t khw = p.kernel_h * p.kernel_w;
        im2col_full_row(p, s.x + (k / khw) * p.in_h * p.in_w, (k % khw) / p.kernel_w, k % p.kernel_w, row);
      } else {
        im2col_pack_panel(&s, n0, k, 1, static_cast<int>(len), row);
      }
      deal_row_any(mr, src, len, panel_stride, dst + (n0 / mr) * panel_stride + k * mr);
    }
  }
}

}  // namespace synet
