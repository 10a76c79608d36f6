// The per-channel body of the direct depthwise 3x3 INT8 convolution
// (common/qdepthwise.h), plain C++ that each kernel set's file compiles with
// its own flags so the tap loops vectorise to its width. Anonymous namespace
// for the reason given in vec.h.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstring>

#include "ref/conv_ref.h"
#include "ref/qgemm_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

// acc[t] += w * (x[t * s] - zp) over one run of output columns. Both factors
// fit int16 (|w| <= 128, |x - zp| <= 255), so the compiler can use a widening
// 16-bit multiply; the sum of nine products needs int32.
inline void tap_run(int32_t* acc, const uint8_t* x, int64_t s, int64_t n, int16_t w, int16_t zp) {
  if (s == 1) {
    for (int64_t t = 0; t < n; ++t) acc[t] += static_cast<int32_t>(w) * static_cast<int16_t>(x[t] - zp);
  } else {
    for (int64_t t = 0; t < n; ++t) acc[t] += static_cast<int32_t>(w) * static_cast<int16_t>(x[t * s] - zp);
  }
}

// Stride 1 with out_w == in_w (same padding): each tap is one loop over the
// flattened plane. The columns whose input lies left / right of the row read
// the neighbouring row instead, so they are multiplied by a 0/1 column mask;
// the run starts and ends inside the image, so no read leaves the plane.
inline void tap_flat(int32_t* acc, const uint8_t* x, const int16_t* mask, int64_t n, int16_t w, int16_t zp) {
  for (int64_t t = 0; t < n; ++t)
    acc[t] += static_cast<int32_t>(w) * static_cast<int16_t>(static_cast<int16_t>(x[t] - zp) * mask[t]);
}

void qdw_channel(const ConvParams& p, const uint8_t* xc, int32_t zp, const int8_t* wc, int64_t ch,
                 const QgemmEpilogue& e, QgemmTileEpilogueFn epilogue, int32_t* acc, const int16_t* masks) {
  const int32_t zero_offset = 0;
  const int64_t ow = p.out_w;
  std::memset(acc, 0, static_cast<size_t>(p.out_h * ow) * sizeof(int32_t));
  if (masks != nullptr) {
    const int64_t plane = p.out_h * ow;
    for (int64_t kh = 0; kh < 3; ++kh) {
      // Output rows whose input row iy = oy*sh - pt + kh*dh is inside the image.
      const int64_t dy = kh * p.dilation_h - p.pad_top;
      int64_t oy0 = 0, oy1 = p.out_h;
      while (oy0 < oy1 && oy0 * p.stride_h + dy < 0) ++oy0;
      while (oy1 > oy0 && (oy1 - 1) * p.stride_h + dy >= p.in_h) --oy1;
      if (oy0 >= oy1) continue;
      for (int64_t kw = 0; kw < 3; ++kw) {
        const int64_t off = kw * p.dilation_w - p.pad_left;
        const int64_t lo = std::max<int64_t>(0, -off), hi = std::min(ow, p.in_w - off);
        if (hi <= lo) continue;
        const auto wv = static_cast<int16_t>(wc[kh * 3 + kw]);
        const int16_t* m = masks + kw * plane;
        if (p.stride_h == 1) {
          // One run from (oy0, lo) to (oy1 - 1, hi): rows are adjacent in both planes.
          const int64_t t0 = oy0 * ow + lo, t1 = (oy1 - 1) * ow + hi;
          tap_flat(acc + t0, xc + (oy0 + dy) * p.in_w + lo + off, m + t0, t1 - t0, wv, static_cast<int16_t>(zp));
        } else {
          for (int64_t oy = oy0; oy < oy1; ++oy)
            tap_flat(acc + oy * ow + lo, xc + (oy * p.stride_h + dy) * p.in_w + lo + off, m + oy * ow + lo, hi - lo,
                     wv, static_cast<int16_t>(zp));
        }
      }
    }
    epilogue(acc, 0, &zero_offset, ch, 0, 1, static_cast<int>(plane), e);
    return;
  }
  for (int64_t kh = 0; kh < 3; ++kh)
    for (int64_t kw = 0; kw < 3; ++kw) {
      const auto wv = static_cast<int16_t>(wc[kh * 3 + kw]);
      const int64_t off = kw * p.dilation_w - p.pad_left;
      const int64_t s = p.stride_w;
      // Output columns whose input column ox*s + off lies inside the row;
      // the others read the zero point, which contributes nothing.
      const int64_t lo = off < 0 ? (-off + s - 1) / s : 0;
      const int64_t hi = p.in_w - 1 - off < 0 ? 0 : std::min(ow, (p.in_w - 1 - off) / s + 1);
      if (hi <= lo) continue;
      for (int64_t oy = 0; oy < p.out_h; ++oy) {
        const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
        if (iy < 0 || iy >= p.in_h) continue;
        tap_run(acc + oy * ow + lo, xc + iy * p.in_w + lo * s + off, s, hi - lo, wv, static_cast<int16_t>(zp));
      }
    }
  // One epilogue call over the whole plane: the output channel is contiguous.
  epilogue(acc, 0, &zero_offset, ch, 0, 1, static_cast<int>(p.out_h * ow), e);
}

}  // namespace
}  // namespace synet
