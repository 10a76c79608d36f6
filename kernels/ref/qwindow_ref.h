// The B operand of a stride-1 convolution whose output rows are as wide as
// its input rows (any kernel size, dilation and padding: every 3x3 "same"
// convolution of the acceptance models). K is ordered (kh, kw, c) as in
// common/qconv_im2col.h, and then row k = (tap, c) at pixel n is
//
//   x[c][n + shift(tap)]   if the tap lands inside the image, else `pad`
//
// with shift(tap) = dy * w + dx, dy = kh * dil_h - pad_top, dx = kw * dil_w -
// pad_left: a constant per tap, because out_w == in_w. So a packer can load a
// panel's row as one contiguous window of the plane and replace the pixels
// whose tap falls outside the image (a mask per panel and tap) by the pad
// value, instead of gathering output-row segments into a row buffer and
// interleaving that in a second pass.
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"
#include "ref/qgemm_ref.h"

namespace synet {

struct QgemmWindowB {
  const uint8_t* x = nullptr;  // first channel of this image and group: [cin][h * w]
  int64_t cin = 0, h = 0, w = 0;
  int64_t kernel_w = 1, taps = 1;
  int64_t dil_h = 1, dil_w = 1, pad_top = 0, pad_left = 0;
  uint8_t pad = 0;  // the input zero point
};

// Whether a convolution can use the window form: stride 1, output as large
// as the input (so pixel n of the output is pixel n of the plane), and
// cin % 4 == 0 so that no 4-k group straddles two taps.
bool qwindow_eligible(const ConvParams& p);

// The window B of one image and group of an eligible p, x its first channel.
QgemmWindowB qwindow_of(const ConvParams& p, const uint8_t* x, uint8_t zero_point);

// Whether pixel n (< h * w) reads inside the image for tap `tap`, and from
// where: the definition every packer follows.
inline bool qwindow_tap_valid(const QgemmWindowB& b, int64_t tap, int64_t n) {
  const int64_t dy = (tap / b.kernel_w) * b.dil_h - b.pad_top, dx = (tap % b.kernel_w) * b.dil_w - b.pad_left;
  const int64_t iy = n / b.w + dy, ix = n % b.w + dx;
  return iy >= 0 && iy < b.h && ix >= 0 && ix < b.w;
}
inline int64_t qwindow_shift(const QgemmWindowB& b, int64_t tap) {
  return ((tap / b.kernel_w) * b.dil_h - b.pad_top) * b.w + (tap % b.kernel_w) * b.dil_w - b.pad_left;
}

// The packed panel [kc/4][nr][4] of rows [k0, k0+kc) and pixels
// [col0, col0+nr), each byte XOR b_xor; columns at or past h * w hold the pad
// value (they are never stored). Needs qwindow_eligible and kc % 4 == 0.
// Element by element: the ground truth of the SIMD packers.
void qwindow_pack_ref(const QgemmWindowB& b, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t b_xor,
                      uint8_t* dst);

}  // namespace synet
