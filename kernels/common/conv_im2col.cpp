#include "common/conv_im2col.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>

#include "common/vecops.h"

namespace synet {

namespace {

// dst[t] = src[t * stride], t < n. Stride 2 (every strided layer we run)
// goes to a kernel set's copy_even: this file is built for the baseline ISA,
// and a loop with a runtime stride stayed one float at a time (the stem's
// and the stride-2 layers' packing was most of their time).
void copy_strided(const float* src, int64_t stride, int64_t n, float* dst, Im2colCopyEvenFn copy_even) {
  if (n <= 0) return;
  if (stride == 1) {
    std::memcpy(dst, src, static_cast<size_t>(n) * sizeof(float));
  } else if (stride == 2) {
    copy_even(src, dst, n);
  } else {
    for (int64_t t = 0; t < n; ++t) dst[t] = src[t * stride];
  }
}

// The source's copy_even, or the portable table's.
Im2colCopyEvenFn copy_even_of(const Im2colSource& s) {
  return s.copy_even != nullptr ? s.copy_even : vec_ops_portable().copy_even;
}

// The run [t0, t1) of columns t < len whose input column ix0 + t*stride lies
// inside [0, in_w); the others read padding.
inline void column_run(int64_t ix0, int64_t len, int64_t stride, int64_t in_w, int64_t* t0, int64_t* t1) {
  *t0 = ix0 < 0 ? std::min(len, (-ix0 + stride - 1) / stride) : 0;
  *t1 = len;
  if (ix0 + (len - 1) * stride >= in_w) *t1 = std::max(*t0, ix0 >= in_w ? 0 : (in_w - 1 - ix0) / stride + 1);
}

inline void zero(float* d, int64_t n) {
  for (int64_t t = 0; t < n; ++t) d[t] = 0.f;
}

}  // namespace

// A panel is one or a few runs of pixels along output rows (segments). Per
// segment, the in-image column run of every kw is found once and (c, kh, kw)
// steps with the row instead of being divided out of k. Packing was 32 % of
// the 7x7 stem's samples on one thread, most of it those divisions and a
// call per row; 21 % with this and the kernel set's copy_even.
void im2col_pack_panel(const void* source, int64_t col0, int64_t k0, int64_t kc, int nr, float* dst) {
  const Im2colSource& s = *static_cast<const Im2colSource*>(source);
  const ConvParams& p = *s.p;
  const Im2colCopyEvenFn copy_even = copy_even_of(s);
  const int64_t khw = p.kernel_h * p.kernel_w;
  const int64_t n_total = p.out_h * p.out_w;
  const int64_t plane = p.in_h * p.in_w;
  const int64_t n_end = std::min<int64_t>(col0 + nr, n_total);
  if (n_end < col0 + nr) {
    // Columns past the last pixel are zero in every row.
    const int64_t live = std::max<int64_t>(0, n_end - col0);
    for (int64_t r = 0; r < kc; ++r) zero(dst + r * nr + live, nr - live);
  }
  constexpr int kMaxTableKw = 16;
  int64_t run0[kMaxTableKw], run1[kMaxTableKw];
  const bool table = p.kernel_w <= kMaxTableKw;
  int64_t n = col0;
  int64_t oy = n / p.out_w, ox = n % p.out_w;
  while (n < n_end) {
    const int64_t len = std::min(n_end - n, p.out_w - ox);
    const int64_t ix_base = ox * p.stride_w - p.pad_left, iy_base = oy * p.stride_h - p.pad_top;
    if (table)
      for (int64_t kw = 0; kw < p.kernel_w; ++kw)
        column_run(ix_base + kw * p.dilation_w, len, p.stride_w, p.in_w, &run0[kw], &run1[kw]);
    int64_t c = k0 / khw, kh = (k0 % khw) / p.kernel_w, kw = k0 % p.kernel_w;
    const float* xc = s.x + c * plane;
    float* d = dst + (n - col0);
    for (int64_t r = 0; r < kc; ++r, d += nr) {
      const int64_t iy = iy_base + kh * p.dilation_h;
      if (iy < 0 || iy >= p.in_h) {
        zero(d, len);
      } else {
        const int64_t ix0 = ix_base + kw * p.dilation_w;
        int64_t t0, t1;
        if (table) {
          t0 = run0[kw];
          t1 = run1[kw];
        } else {
          column_run(ix0, len, p.stride_w, p.in_w, &t0, &t1);
        }
        zero(d, t0);
        copy_strided(xc + iy * p.in_w + ix0 + t0 * p.stride_w, p.stride_w, t1 - t0, d + t0, copy_even);
        zero(d + t1, len - t1);
      }
      if (++kw == p.kernel_w) {
        kw = 0;
        if (++kh == p.kernel_h) {
          kh = 0;
          xc += plane;
        }
      }
    }
    n += len;
    ox = 0;
    ++oy;
  }
}

namespace {

// Deals `rows` consecutive im2col rows (k, k+1, ...; row r at src[r], `len`
// pixels each) out to the panels: panel q gets, for each row, its MR floats
// at d + q * panel_stride + r * MR, so each panel receives rows·MR contiguous
// floats per visit. (Grouping the rows alone measured no faster than one row
// at a time; the gain in im2col_pack_a came from the copies below and the
// shifted-plane rows of im2col_full_row.)
template <int MR>
void deal_rows(const float* const* src, int rows, int64_t len, int64_t panel_stride, float* d) {
  int64_t j = 0;
  // memcpy of a constant MR floats is one vector move; the plain loop stayed
  // scalar, as d might alias the rows.
  for (; j + MR <= len; j += MR, d += panel_stride)
    for (int r = 0; r < rows; ++r) std::memcpy(d + r * MR, src[r] + j, MR * sizeof(float));
  if (j < len) {
    const int rest = static_cast<int>(len - j);
    for (int r = 0; r < rows; ++r) {
      for (int t = 0; t < rest; ++t) d[r * MR + t] = src[r][j + t];
      for (int t = rest; t < MR; ++t) d[r * MR + t] = 0.f;
    }
  }
}

// Row (c, kh, kw) of im2col over all pixels, for maps small enough to take
// in one piece. The in-image column range of an output row depends only on
// kw, so it is found once per row of B, not once per output row as the
// general segment gatherer does (that overhead dominates 7x7 and 14x14 maps).
void im2col_full_row(const ConvParams& p, const float* xc, int64_t kh, int64_t kw, Im2colCopyEvenFn copy_even,
                     float* d) {
  const int64_t ow = p.out_w, sw = p.stride_w;
  const int64_t ix0 = kw * p.dilation_w - p.pad_left;
  int64_t t0, t1;
  column_run(ix0, ow, sw, p.in_w, &t0, &t1);
  if (sw == 1 && p.stride_h == 1 && p.in_w == ow && std::abs(ix0) < ow) {
    // A "same" convolution: the row is the plane shifted by (dy, ix0), one
    // contiguous copy; what wraps around a row edge lands in the columns
    // outside [t0, t1), which are zeroed after it. Row by row this was 14
    // short copies per row of a 14x14 map, mostly loop overhead.
    const int64_t dy = kh * p.dilation_h - p.pad_top, plane = p.in_h * p.in_w;
    const int64_t oy0 = std::clamp<int64_t>(-dy, 0, p.out_h), oy1 = std::clamp<int64_t>(p.in_h - dy, oy0, p.out_h);
    const int64_t shift = dy * p.in_w + ix0;  // source index = output index + shift
    const int64_t n0 = std::max(oy0 * ow, -shift), n1 = std::min(oy1 * ow, plane - shift);
    std::fill(d, d + oy0 * ow, 0.f);
    if (n1 > n0) std::memcpy(d + n0, xc + n0 + shift, static_cast<size_t>(n1 - n0) * sizeof(float));
    for (int64_t oy = oy0; oy < oy1; ++oy) {
      for (int64_t t = 0; t < t0; ++t) d[oy * ow + t] = 0.f;
      for (int64_t t = t1; t < ow; ++t) d[oy * ow + t] = 0.f;
    }
    std::fill(d + oy1 * ow, d + p.out_h * ow, 0.f);
    return;
  }
  for (int64_t oy = 0; oy < p.out_h; ++oy, d += ow) {
    const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
    if (iy < 0 || iy >= p.in_h) {
      for (int64_t t = 0; t < ow; ++t) d[t] = 0.f;
      continue;
    }
    const float* src = xc + iy * p.in_w + ix0;
    for (int64_t t = 0; t < t0; ++t) d[t] = 0.f;
    copy_strided(src + t0 * sw, sw, t1 - t0, d + t0, copy_even);
    for (int64_t t = t1; t < ow; ++t) d[t] = 0.f;
  }
}

void deal_rows_any(int mr, const float* const* src, int rows, int64_t len, int64_t panel_stride, float* d) {
  switch (mr) {
    case 4: deal_rows<4>(src, rows, len, panel_stride, d); return;
    case 6: deal_rows<6>(src, rows, len, panel_stride, d); return;
    case 8: deal_rows<8>(src, rows, len, panel_stride, d); return;
    case 12: deal_rows<12>(src, rows, len, panel_stride, d); return;
    default: break;
  }
  int64_t j = 0;
  for (; j < len; j += mr, d += panel_stride)
    for (int r = 0; r < rows; ++r)
      for (int t = 0; t < mr; ++t) d[r * mr + t] = j + t < len ? src[r][j + t] : 0.f;
}

}  // namespace

void im2col_pack_a(const Im2colSource& s, int mr, int64_t k0, int64_t k1, float* dst) {
  const ConvParams& p = *s.p;
  const int64_t pixels = p.out_h * p.out_w;
  const int64_t k_total = p.in_c / p.group * p.kernel_h * p.kernel_w;
  const int64_t panel_stride = k_total * mr;
  const bool pointwise = conv_is_pointwise(p);
  const Im2colCopyEvenFn copy_even = copy_even_of(s);
  const int64_t khw = p.kernel_h * p.kernel_w;
  // kGroup im2col rows at a time, in pixel chunks that keep them in L1, then
  // dealt out to the panels (deal_rows says why in groups).
  constexpr int kGroup = 8;
  constexpr int64_t kChunk = 480;  // a multiple of every MR (4, 6, 8, 12)
  float rows[kGroup][kChunk];
  const float* src[kGroup];
  for (int64_t k = k0; k < k1; k += kGroup) {
    const int g = static_cast<int>(std::min<int64_t>(kGroup, k1 - k));
    for (int64_t n0 = 0; n0 < pixels; n0 += kChunk) {
      const int64_t len = std::min(kChunk, pixels - n0);
      for (int r = 0; r < g; ++r) {
        const int64_t kr = k + r;
        src[r] = rows[r];
        if (pointwise) {
          src[r] = s.x + kr * pixels + n0;
        } else if (len == pixels) {
          im2col_full_row(p, s.x + (kr / khw) * p.in_h * p.in_w, (kr % khw) / p.kernel_w, kr % p.kernel_w,
                          copy_even, rows[r]);
        } else {
          im2col_pack_panel(&s, n0, kr, 1, static_cast<int>(len), rows[r]);
        }
      }
      deal_rows_any(mr, src, g, len, panel_stride, dst + (n0 / mr) * panel_stride + k * mr);
    }
  }
}

}  // namespace synet
