#include "ref/qwindow_ref.h"

namespace synet {

bool qwindow_eligible(const ConvParams& p) {
  if (p.group < 1 || p.in_c % p.group != 0) return false;
  const int64_t cin = p.in_c / p.group;
  return p.stride_h == 1 && p.stride_w == 1 && p.in_h == p.out_h && p.in_w == p.out_w && cin > 0 && cin % 4 == 0;
}

QgemmWindowB qwindow_of(const ConvParams& p, const uint8_t* x, uint8_t zero_point) {
  return {x,           p.in_c / p.group, p.in_h,     p.in_w,     p.kernel_w, p.kernel_h * p.kernel_w,
          p.dilation_h, p.dilation_w,     p.pad_top, p.pad_left, zero_point};
}

void qwindow_pack_ref(const QgemmWindowB& b, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t b_xor,
                      uint8_t* dst) {
  const int64_t plane = b.h * b.w;
  for (int64_t g = 0; g < kc / 4; ++g)
    for (int j = 0; j < nr; ++j)
      for (int q = 0; q < 4; ++q) {
        const int64_t k = k0 + 4 * g + q, n = col0 + j;
        const int64_t tap = k / b.cin, c = k % b.cin;
        const bool inside = n < plane && qwindow_tap_valid(b, tap, n);
        const uint8_t v = inside ? b.x[c * plane + n + qwindow_shift(b, tap)] : b.pad;
        dst[(g * nr + j) * 4 + q] = static_cast<uint8_t>(v ^ b_xor);
      }
}

}  // namespace synet
