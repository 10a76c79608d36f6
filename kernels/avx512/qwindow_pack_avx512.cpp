// The window packer of the avx512 set (ref/qwindow_ref.h): one masked load
// per B row straight from the image plane (the mask puts the pad value where
// the tap falls outside the image and never touches those bytes, so a window
// that starts before the plane or runs past it does not fault), then the
// 4-row byte interleave in registers and nr/16 full stores per 4-k group.
// It replaces the row gather + second interleave pass, which took about 14 %
// of lort_r50_psp's INT8 run.
#include <immintrin.h>

#include <algorithm>

#include "common/qgemm.h"
#include "ref/qwindow_ref.h"

namespace synet {

namespace {

// Bit j: pixel col0 + j reads inside the image for this tap.
uint64_t tap_mask(const QgemmWindowB& b, int64_t tap, int64_t col0, int nr) {
  const int64_t plane = b.h * b.w;
  const int64_t dy = (tap / b.kernel_w) * b.dil_h - b.pad_top, dx = (tap % b.kernel_w) * b.dil_w - b.pad_left;
  uint64_t m = 0;
  int64_t oy = col0 / b.w, ox = col0 % b.w;
  for (int j = 0; j < nr && col0 + j < plane; ++j) {
    const int64_t iy = oy + dy, ix = ox + dx;
    if (iy >= 0 && iy < b.h && ix >= 0 && ix < b.w) m |= uint64_t{1} << j;
    if (++ox == b.w) {
      ox = 0;
      ++oy;
    }
  }
  return m;
}

// Four rows of 64 bytes into [64][4]; `chunks` 64-byte blocks (16 columns
// each) are stored. Unpacking works within 128-bit lanes, so the four
// results hold columns {0-3, 16-19, 32-35, 48-51}, {4-7, ...} and so on; a
// 4x4 transpose of the lanes puts 16 consecutive columns in each register.
// The zero-masked form with a full mask: GCC 12 warns (-Wmaybe-uninitialized)
// on the unmasked shuffle's undefined pass-through source.
#define SYNET_LANES(a, b, imm) _mm512_maskz_shuffle_i32x4(static_cast<__mmask16>(0xFFFF), a, b, imm)

inline void interleave4(__m512i r0, __m512i r1, __m512i r2, __m512i r3, int chunks, uint8_t* d) {
  const __m512i ab_lo = _mm512_unpacklo_epi8(r0, r1), ab_hi = _mm512_unpackhi_epi8(r0, r1);
  const __m512i cd_lo = _mm512_unpacklo_epi8(r2, r3), cd_hi = _mm512_unpackhi_epi8(r2, r3);
  const __m512i x0 = _mm512_unpacklo_epi16(ab_lo, cd_lo), x1 = _mm512_unpackhi_epi16(ab_lo, cd_lo);
  const __m512i x2 = _mm512_unpacklo_epi16(ab_hi, cd_hi), x3 = _mm512_unpackhi_epi16(ab_hi, cd_hi);
  const __m512i t0 = SYNET_LANES(x0, x1, 0x44), t1 = SYNET_LANES(x2, x3, 0x44);
  _mm512_storeu_si512(d, SYNET_LANES(t0, t1, 0x88));
  if (chunks > 1) _mm512_storeu_si512(d + 64, SYNET_LANES(t0, t1, 0xDD));
  if (chunks > 2) {
    const __m512i t2 = SYNET_LANES(x0, x1, 0xEE), t3 = SYNET_LANES(x2, x3, 0xEE);
    _mm512_storeu_si512(d + 128, SYNET_LANES(t2, t3, 0x88));
    if (chunks > 3) _mm512_storeu_si512(d + 192, SYNET_LANES(t2, t3, 0xDD));
  }
}
#undef SYNET_LANES

void pack_window_avx512(const QgemmWindowB& b, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t b_xor,
                        uint8_t* dst) {
  const int64_t plane = b.h * b.w;
  const int chunks = nr / 16;
  const __m512i padv = _mm512_set1_epi8(static_cast<char>(b.pad));
  const __m512i xv = _mm512_set1_epi8(static_cast<char>(b_xor));
  for (int64_t k = k0; k < k0 + kc;) {
    const int64_t tap = k / b.cin, c0 = k % b.cin;
    const int64_t run = std::min(k0 + kc - k, b.cin - c0);  // a multiple of 4: cin and kc are
    const __mmask64 m = tap_mask(b, tap, col0, nr);
    const uint8_t* src = b.x + c0 * plane + col0 + qwindow_shift(b, tap);
    uint8_t* d = dst + (k - k0) * nr;
    for (int64_t r = 0; r < run; r += 4, src += 4 * plane, d += 4 * nr) {
      __m512i v[4];
      for (int q = 0; q < 4; ++q) {
        const uint8_t* row = src + q * plane;
        v[q] = _mm512_xor_si512(_mm512_mask_loadu_epi8(padv, m, row), xv);
        // The next panel reads the nr bytes after these from the same planes:
        // hundreds of planes are too many streams for the hardware prefetcher.
        _mm_prefetch(reinterpret_cast<const char*>(row + 2 * nr - 1), _MM_HINT_T0);
      }
      interleave4(v[0], v[1], v[2], v[3], chunks, d);
    }
    k += run;
  }
}

}  // namespace

QgemmWindowPackFn qgemm_window_pack_avx512() { return pack_window_avx512; }

}  // namespace synet
