// A convolution of a resized (upsampled) map, Y = Conv(Resize(P), W) + R,
// the form the importer gives a convolution over the pyramid-pooling
// branches of a PSP head (pass_fuse_resize_conv.cpp): the Concat of the trunk
// features with bilinear upsamplings of 1x1 .. 6x6 pooled maps, convolved by
// a 3x3, is the trunk's convolution plus one of these per branch.
//
// This reference does exactly that: it resizes P into scratch
// (resize2d_f32_ref) and convolves the result (conv2d_f32_ref), so it is the
// ground truth the factorised kernel (common/resize_conv.h) is tested against.
#pragma once

#include <cstddef>
#include <cstdint>

#include "ref/conv_ref.h"
#include "ref/resize_ref.h"

namespace synet {

struct ResizeConvParams {
  int64_t in_h = 1, in_w = 1;  // P's spatial size (the small map)
  // The convolution over the resized map: conv.in_h / conv.in_w are the
  // resized size, conv.in_c is P's channels; group 1, no activation.
  ConvParams conv;
  ResizeMode mode = ResizeMode::kLinear;
  const ResizeAxisTable* rows = nullptr;  // conv.in_h entries over in_h
  const ResizeAxisTable* cols = nullptr;  // conv.in_w entries over in_w
};

// Floats of scratch resize_conv_f32_ref needs: one resized batch item.
size_t resize_conv_ref_scratch_floats(const ResizeConvParams& p);

// p: [batch, C, in_h, in_w]; w: [O, C, kh, kw]; residual: Y's shape or null.
void resize_conv_f32_ref(const ResizeConvParams& p, const float* x, const float* w, const float* residual, float* y,
                         float* scratch, ThreadPool* pool);

}  // namespace synet
