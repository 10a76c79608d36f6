// Implicit-GEMM packing for INT8 convolution: the QGEMM driver asks for B
// rows k [k0, k0+kc) x pixels [col0, col0+nr) at a time and this gathers them
// straight from the NCHW uint8 image, so im2col(X) never exists. Row k is
// (kh, kw, c) — tap-major, channel-minor, so QConv packs its weights as
// [oc][kh][kw][c] — because then a run of consecutive rows shares one tap and
// the geometry of its row segments (bounds, padding) is worked out once per
// run, not per row; column n is output pixel (n / out_w, n % out_w). Padding
// is the input zero point, not 0: it must stand for a real 0.0, which
// contributes nothing once the zero point is subtracted.
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"

namespace synet {

struct QIm2colSource {
  const ConvParams* p = nullptr;
  const uint8_t* x = nullptr;  // first input channel of this image and group: [in_c/group, in_h, in_w]
  uint8_t pad = 0;             // the input zero point
};

// d[t] = s[2t] for t in [t0, t1), where s[0 .. avail) may be read: the
// stride-2 layers (stems, each stage's first block) gather every other byte.
void qcopy_stride2(uint8_t* d, const uint8_t* s, int64_t t0, int64_t t1, int64_t avail);

// QgemmPackBFn over a QIm2colSource.
void qim2col_pack_rows(const void* source, int64_t col0, int64_t k0, int64_t kc, int nr, uint8_t* dst);

}  // namespace synet
