#include "ref/resize_conv_ref.h"

namespace synet {

size_t resize_conv_ref_scratch_floats(const ResizeConvParams& p) {
  return static_cast<size_t>(p.conv.in_c * p.conv.in_h * p.conv.in_w);
}

void resize_conv_f32_ref(const ResizeConvParams& p, const float* x, const float* w, const float* residual, float* y,
                         float* scratch, ThreadPool* pool) {
  const ConvParams& c = p.conv;
  ResizeParams rp;
  rp.planes = c.in_c;
  rp.in_h = p.in_h;
  rp.in_w = p.in_w;
  rp.out_h = c.in_h;
  rp.out_w = c.in_w;
  rp.mode = p.mode;
  rp.rows = p.rows;
  rp.cols = p.cols;
  ConvParams one = c;
  one.batch = 1;
  const int64_t x_item = c.in_c * p.in_h * p.in_w, y_item = c.out_c * c.out_h * c.out_w;
  for (int64_t b = 0; b < c.batch; ++b) {
    resize2d_f32_ref(rp, x + b * x_item, scratch, pool);
    conv2d_f32_ref(one, scratch, w, nullptr, residual != nullptr ? residual + b * y_item : nullptr, y + b * y_item,
                   pool);
  }
}

}  // namespace synet
