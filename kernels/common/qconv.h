// INT8 convolution on top of QGEMM (scheme and requantisation: ref/qgemm_ref.h;
// ground truth: ref/qconv_ref.h). Per image and group the convolution is
//   Y[oc, pix] = requant( W[oc, (c, kh, kw)] x (im2col(X)[(c, kh, kw), pix] - in_zp) )
// and one of three algorithms computes it, chosen at create():
//   kPointwise:  1x1, stride 1, no padding: B is X itself ([C/g][H*W]); the
//                driver only packs its panels.
//   kImplicit:   any kernel / stride / dilation / padding / groups: the B
//                panels are gathered from X on the fly (common/qconv_im2col.h),
//                padding with the input zero point.
//   kDepthwise:  3x3 with group == in_c == out_c (any stride, dilation and
//                padding): a direct kernel (common/qdepthwise.h), whose int32
//                rows go through the set's vectorised requant epilogue.
//   kSpaceToDepth: a stride-2 stem (7x7 over 3 channels): the image is
//                rearranged into 4x the channels at half the size, and the
//                equivalent stride-1 convolution runs as kImplicit on it
//                (common/qconv_s2d.h).
// Weights are packed once here; run() never allocates (scratch_bytes()).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/qdepthwise.h"
#include "common/qgemm.h"
#include "ref/conv_ref.h"
#include "synet/status.h"

namespace synet {

enum class QConvAlgo : uint8_t { kPointwise, kImplicit, kDepthwise, kSpaceToDepth };

struct QConv {
  ConvParams p;
  ConvParams s2d;  // kSpaceToDepth: the stride-1 convolution the GEMM runs (one image)
  int32_t in_zp = 0;
  QConvAlgo algo = QConvAlgo::kImplicit;
  QgemmPlan plan;                    // GEMM algorithms: one group's GEMM
  std::vector<QgemmWeights> weights;  // per group
  std::vector<int8_t> dw_weights;    // depthwise: [C][9]
  QgemmTileEpilogueFn epilogue = nullptr;  // depthwise: the set's requant epilogue
  QdwChannelFn dw_channel = nullptr;       // depthwise: the set's channel body
  int threads = 1;

  size_t scratch_bytes() const;
  // "qconv_implicit/qgemm_u8s8_8x48__avx512vnni" and the like, for profiles.
  std::string name() const;
};

// w: OIHW int8 [out_c, in_c/group, kernel_h, kernel_w]. Fails (Unsupported)
// on a K = in_c/group * kh * kw too large for exact int32 sums.
Status qconv_create(const ConvParams& p, const int8_t* w, int32_t in_zp, IsaLevel isa, const CpuFeatures* cpu,
                    int num_threads, QConv* out, bool allow_dot = true);

// x: [batch, in_c, in_h, in_w] uint8; ep as in qconv2d_ref (ep.c the whole
// output). scratch: conv.scratch_bytes(), 64-byte aligned.
void qconv_run(const QConv& conv, const uint8_t* x, const QgemmEpilogue& ep, void* scratch, ThreadPool* pool);

}  // namespace synet
