// The convolution layers the FP32 and INT8 kernel benchmarks time: those
// KERNEL-ANCHORS.md measures oneDNN and XNNPACK on (the LORT trunk and PSP
// head at 30x40, the stem, the LR-ASPP depthwise, ResNet-50's narrow
// stages). One table, so both benchmarks report the same shapes.
#pragma once

#include <cstdint>

#include "ref/conv_ref.h"

namespace synet::bench {

struct Layer {
  const char* name;
  int64_t c, h, w, oc, k, stride, dil, group;
};

inline constexpr Layer kBenchLayers[] = {
    {"psp_bottleneck_3x3_4096to512_30x40", 4096, 30, 40, 512, 3, 1, 1, 1},
    {"layer3_3x3_256_dil2_30x40", 256, 30, 40, 256, 3, 1, 2, 1},
    {"layer3_3x3_256_dil1_30x40", 256, 30, 40, 256, 3, 1, 1, 1},
    {"layer4_3x3_512_dil4_30x40", 512, 30, 40, 512, 3, 1, 4, 1},
    {"conv1x1_1024to256_30x40", 1024, 30, 40, 256, 1, 1, 1, 1},
    {"layer4_1x1_1024to2048_30x40", 1024, 30, 40, 2048, 1, 1, 1, 1},
    {"layer4_1x1_512to2048_30x40", 512, 30, 40, 2048, 1, 1, 1, 1},
    {"layer4_1x1_2048to512_30x40", 2048, 30, 40, 512, 1, 1, 1, 1},
    {"stem_7x7s2_3to64_240x320", 3, 240, 320, 64, 7, 2, 1, 1},
    {"depthwise_3x3_960_15x20", 960, 15, 20, 960, 3, 1, 1, 960},
    {"resnet_layer1_3x3_64_56x56", 64, 56, 56, 64, 3, 1, 1, 1},
    {"resnet_layer1_1x1_64to256_56x56", 64, 56, 56, 256, 1, 1, 1, 1},
    {"resnet_layer1_1x1_256to64_56x56", 256, 56, 56, 64, 1, 1, 1, 1},
    {"resnet_layer2_3x3s2_128_56x56", 128, 56, 56, 128, 3, 2, 1, 1},
    {"resnet_layer3_1x1_1024to256_14x14", 1024, 14, 14, 256, 1, 1, 1, 1},
    {"resnet_layer3_1x1_256to1024_14x14", 256, 14, 14, 1024, 1, 1, 1, 1},
    {"resnet_layer3_1x1s2_512to1024_28x28", 512, 28, 28, 1024, 1, 2, 1, 1},
    {"resnet_layer3_3x3_256_14x14", 256, 14, 14, 256, 3, 1, 1, 1},
    {"resnet_layer4_3x3_512_7x7", 512, 7, 7, 512, 3, 1, 1, 1},
    {"resnet_layer4_1x1_512to2048_7x7", 512, 7, 7, 2048, 1, 1, 1, 1},
};

// Batch 1, "same" padding (dil * (k - 1) / 2 on each side).
inline ConvParams conv_params(const Layer& l) {
  ConvParams p;
  p.in_c = l.c;
  p.in_h = l.h;
  p.in_w = l.w;
  p.out_c = l.oc;
  p.kernel_h = p.kernel_w = l.k;
  p.stride_h = p.stride_w = l.stride;
  p.dilation_h = p.dilation_w = l.dil;
  p.pad_top = p.pad_left = l.dil * (l.k - 1) / 2;
  p.group = l.group;
  p.out_h = (l.h + 2 * p.pad_top - l.dil * (l.k - 1) - 1) / l.stride + 1;
  p.out_w = (l.w + 2 * p.pad_left - l.dil * (l.k - 1) - 1) / l.stride + 1;
  return p;
}

}  // namespace synet::bench
