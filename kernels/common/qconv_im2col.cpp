#include "common/qconv_im2col.h"

#include <algorithm>
#include <cstring>

#if defined(__SSE2__)
#include <emmintrin.h>
#elif defined(__aarch64__)
#include <arm_neon.h>
#endif

namespace synet {

// 16 bytes at a time with the baseline SIMD of each architecture (SSE2: keep
// the low byte of each 16-bit pair and pack; NEON: vld2 de-interleaves).
void qcopy_stride2(uint8_t* d, const uint8_t* s, int64_t t0, int64_t t1, int64_t avail) {
  int64_t t = t0;
#if defined(__SSE2__)
  const __m128i low = _mm_set1_epi16(0x00FF);
  for (; t + 16 <= t1 && 2 * t + 32 <= avail; t += 16) {
    const __m128i a = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 2 * t));
    const __m128i b = _mm_loadu_si128(reinterpret_cast<const __m128i*>(s + 2 * t + 16));
    _mm_storeu_si128(reinterpret_cast<__m128i*>(d + t), _mm_packus_epi16(_mm_and_si128(a, low), _mm_and_si128(b, low)));
  }
#elif defined(__aarch64__)
  for (; t + 16 <= t1 && 2 * t + 32 <= avail; t += 16) vst1q_u8(d + t, vld2q_u8(s + 2 * t).val[0]);
#endif
  for (; t < t1; ++t) d[t] = s[2 * t];
}

namespace {

// d[t] = x[iy][ix0 + t*stride] for t < len, or the pad value outside the image.
void gather_segment(const uint8_t* plane, int64_t in_h, int64_t in_w, int64_t iy, int64_t ix0, int64_t stride,
                    int64_t len, uint8_t pad, uint8_t* d) {
  if (iy < 0 || iy >= in_h) {
    std::memset(d, pad, static_cast<size_t>(len));
    return;
  }
  const uint8_t* row = plane + iy * in_w;
  // Columns t with 0 <= ix0 + t*stride < in_w form one run [t0, t1).
  int64_t t0 = 0;
  if (ix0 < 0) t0 = std::min(len, (-ix0 + stride - 1) / stride);
  int64_t t1 = len;
  if (ix0 + (len - 1) * stride >= in_w) t1 = std::max(t0, ix0 >= in_w ? 0 : (in_w - 1 - ix0) / stride + 1);
  if (t0 > 0) std::memset(d, pad, static_cast<size_t>(t0));
  if (stride == 1) {
    if (t1 > t0) std::memcpy(d + t0, row + ix0 + t0, static_cast<size_t>(t1 - t0));
  } else if (stride == 2 && t1 > t0) {
    // From the first column read, so no pointer before the row is formed.
    const int64_t first = ix0 + 2 * t0;
    qcopy_stride2(d + t0, row + first, 0, t1 - t0, in_w - first);
  } else {
    for (int64_t t = t0; t < t1; ++t) d[t] = row[ix0 + t * stride];
  }
  if (len > t1) std::memset(d + t1, pad, static_cast<size_t>(len - t1));
}

// A copy of n bytes (n <= a few dozen: one output-row segment) as a few
// fixed-size, possibly overlapping moves instead of a memcpy call: this runs
// once per (k row, segment) of every B panel, so its fixed cost matters.
inline void copy_short(uint8_t* d, const uint8_t* s, int64_t n) {
  if (n >= 16) {
    int64_t i = 0;
    for (; i + 16 <= n; i += 16) std::memcpy(d + i, s + i, 16);
    if (i < n) std::memcpy(d + n - 16, s + n - 16, 16);
  } else if (n >= 8) {
    std::memcpy(d, s, 8);
    std::memcpy(d + n - 8, s + n - 8, 8);
  } else if (n >= 4) {
    std::memcpy(d, s, 4);
    std::memcpy(d + n - 4, s + n - 4, 4);
  } else {
    for (int64_t i = 0; i < n; ++i) d[i] = s[i];
  }
}

// n bytes of the pad value, the same way.
inline void fill_short(uint8_t* d, uint8_t v, int64_t n) {
  uint8_t block[16];
  std::memset(block, v, 16);
  if (n >= 16) {
    int64_t i = 0;
    for (; i + 16 <= n; i += 16) std::memcpy(d + i, block, 16);
    if (i < n) std::memcpy(d + n - 16, block, 16);
  } else {
    for (int64_t i = 0; i < n; ++i) d[i] = v;
  }
}

// The pixels [col0, col0+nr) as runs along output rows: the same for every
// k row of the panel, so they are worked out once per call.
struct Segment {
  int64_t oy, ox, len, j;
};

}  // namespace

void qim2col_pack_rows(const void* source, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t* dst) {
  const QIm2colSource& s = *static_cast<const QIm2colSource*>(source);
  const ConvParams& p = *s.p;
  const int64_t n_total = p.out_h * p.out_w;
  const int64_t plane = p.in_h * p.in_w;
  const int64_t cin = p.in_c / p.group;
  Segment segs[256];
  int count = 0;
  int64_t tail = nr;  // columns from here on lie past the last pixel
  {
    int64_t n = col0, j = 0;
    while (j < nr && n < n_total && count < 256) {
      const int64_t oy = n / p.out_w, ox = n % p.out_w;
      const int64_t len = std::min<int64_t>(nr - j, p.out_w - ox);
      segs[count++] = {oy, ox, len, j};
      j += len;
      n += len;
    }
    tail = j;
  }
  // Rows come in runs of one tap (kh, kw) over consecutive channels: work out
  // where each segment reads for the tap once, then only the plane changes.
  struct TapSegment {
    int64_t src, t0, t1;  // stride 1: columns [t0, t1) from plane offset src + t0; padding elsewhere
    int64_t iy, ix0;      // other strides: for gather_segment
    bool row_ok;
  };
  TapSegment ts[256];
  for (int64_t r = 0, k = k0; r < kc;) {
    const int64_t tap = k / cin, c0 = k % cin;
    const int64_t kh = tap / p.kernel_w, kw = tap % p.kernel_w;
    const int64_t run = std::min(kc - r, cin - c0);
    const int64_t dy = kh * p.dilation_h - p.pad_top, dx = kw * p.dilation_w - p.pad_left;
    for (int i = 0; i < count; ++i) {
      const Segment& g = segs[i];
      TapSegment& t = ts[i];
      t.iy = g.oy * p.stride_h + dy;
      t.ix0 = g.ox * p.stride_w + dx;
      t.row_ok = t.iy >= 0 && t.iy < p.in_h;
      t.t0 = t.ix0 < 0 ? std::min(g.len, -t.ix0) : 0;
      t.t1 = std::max(t.t0, std::min(g.len, p.in_w - t.ix0));
      t.src = t.iy * p.in_w + t.ix0;
    }
    for (int64_t rr = 0; rr < run; ++rr) {
      const uint8_t* xc = s.x + (c0 + rr) * plane;
      uint8_t* d = dst + (r + rr) * nr;
      for (int i = 0; i < count; ++i) {
        const Segment& g = segs[i];
        const TapSegment& t = ts[i];
        uint8_t* dj = d + g.j;
        if (p.stride_w != 1) {
          gather_segment(xc, p.in_h, p.in_w, t.iy, t.ix0, p.stride_w, g.len, s.pad, dj);
        } else if (!t.row_ok) {
          fill_short(dj, s.pad, g.len);
        } else {
          // The next panel reads the nr bytes after these from the same
          // planes; 512+ planes are too many streams for the hardware
          // prefetcher, so fetch them now, a whole M sweep ahead of use.
          __builtin_prefetch(xc + t.src + t.t1 + nr);
          for (int64_t q = 0; q < t.t0; ++q) dj[q] = s.pad;
          copy_short(dj + t.t0, xc + t.src + t.t0, t.t1 - t.t0);
          for (int64_t q = t.t1; q < g.len; ++q) dj[q] = s.pad;
        }
      }
      if (tail < nr) fill_short(d + tail, s.pad, nr - tail);
    }
    r += run;
    k += run;
  }
}

}  // namespace synet
