#include "ref/qconv_ref.h"

#include <vector>

namespace synet {

QgemmEpilogue qconv_image_epilogue(const ConvParams& p, const QgemmEpilogue& ep, int64_t n) {
  QgemmEpilogue e = ep;
  const int64_t image = p.out_c * p.out_h * p.out_w;
  const size_t elem = ep.out == QOutType::kF32 ? sizeof(float) : 1;
  e.c = static_cast<std::byte*>(ep.c) + static_cast<size_t>(n * image) * elem;
  if (ep.residual != nullptr) e.residual = ep.residual + n * image;
  e.ldc = p.out_h * p.out_w;
  e.ld_residual = p.out_h * p.out_w;
  return e;
}

void qconv2d_ref(const ConvParams& p, const uint8_t* x, int32_t in_zp, const int8_t* w, const QgemmEpilogue& ep) {
  const int64_t icg = p.in_c / p.group, ocg = p.out_c / p.group;
  const int64_t hw = p.out_h * p.out_w;
  std::vector<int32_t> acc(static_cast<size_t>(hw));
  for (int64_t n = 0; n < p.batch; ++n) {
    const QgemmEpilogue e = qconv_image_epilogue(p, ep, n);
    for (int64_t oc = 0; oc < p.out_c; ++oc) {
      const int64_t g = oc / ocg;
      for (int64_t oy = 0; oy < p.out_h; ++oy)
        for (int64_t ox = 0; ox < p.out_w; ++ox) {
          int32_t s = 0;
          for (int64_t c = 0; c < icg; ++c)
            for (int64_t kh = 0; kh < p.kernel_h; ++kh)
              for (int64_t kw = 0; kw < p.kernel_w; ++kw) {
                const int64_t iy = oy * p.stride_h - p.pad_top + kh * p.dilation_h;
                const int64_t ix = ox * p.stride_w - p.pad_left + kw * p.dilation_w;
                int32_t xv = in_zp;
                if (iy >= 0 && iy < p.in_h && ix >= 0 && ix < p.in_w)
                  xv = x[((n * p.in_c + g * icg + c) * p.in_h + iy) * p.in_w + ix];
                s += static_cast<int32_t>(w[((oc * icg + c) * p.kernel_h + kh) * p.kernel_w + kw]) * (xv - in_zp);
              }
          acc[static_cast<size_t>(oy * p.out_w + ox)] = s;
        }
      qgemm_epilogue_ref(acc.data(), 0, oc, 0, 1, hw, e);
    }
  }
}

}  // namespace synet
