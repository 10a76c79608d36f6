// The requantising INT8 GEMM epilogue for aarch64 (ref/qgemm_ref.h, operation
// for operation: vmulq / vaddq kept apart by -ffp-contract=off, vcvtnq rounds
// to nearest even like nearbyint), shared by the plain-NEON and dotprod
// micro-kernels. Anonymous namespace for the reason given in vec.h.
#pragma once

#include <arm_neon.h>

#include <algorithm>
#include <cstring>

#include "ref/qgemm_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

void tile_epilogue(const int32_t* acc, int acc_ld, const int32_t* row_offset, int64_t row0, int64_t col0, int m,
                   int n, const QgemmEpilogue& ep) {
  for (int i = 0; i < m; ++i) {
    const int64_t r = row0 + i;
    const int32x4_t off = vdupq_n_s32(row_offset[i]);
    const float32x4_t sc = vdupq_n_f32(ep.scale[r]);
    const float32x4_t bi = vdupq_n_f32(ep.bias != nullptr ? ep.bias[r] : 0.f);
    const int32_t* a = acc + static_cast<int64_t>(i) * acc_ld;
    if (ep.out == QOutType::kU8) {
      const float32x4_t lo = vdupq_n_f32(static_cast<float>(ep.out_min - ep.out_zp));
      const float32x4_t hi = vdupq_n_f32(static_cast<float>(ep.out_max - ep.out_zp));
      const int32x4_t zp = vdupq_n_s32(ep.out_zp), rzp = vdupq_n_s32(ep.res_zp);
      const float32x4_t rs = vdupq_n_f32(ep.res_scale);
      uint8_t* out = static_cast<uint8_t*>(ep.c) + r * ep.ldc + col0;
      const uint8_t* res = ep.residual != nullptr ? ep.residual + r * ep.ld_residual + col0 : nullptr;
      for (int j = 0; j < n; j += 4) {
        const int len = std::min(4, n - j);
        float32x4_t v = vmulq_f32(vcvtq_f32_s32(vaddq_s32(vld1q_s32(a + j), off)), sc);
        v = vaddq_f32(v, bi);
        if (res != nullptr) {
          uint8_t rb[8] = {};
          std::memcpy(rb, res + j, static_cast<size_t>(len));
          const int32x4_t ri = vreinterpretq_s32_u32(vmovl_u16(vget_low_u16(vmovl_u8(vld1_u8(rb)))));
          v = vaddq_f32(v, vmulq_f32(vcvtq_f32_s32(vsubq_s32(ri, rzp)), rs));
        }
        v = vminq_f32(vmaxq_f32(v, lo), hi);
        const int32x4_t q = vaddq_s32(vcvtnq_s32_f32(v), zp);
        const uint16x4_t q16 = vqmovun_s32(q);
        uint8_t ob[8];
        vst1_u8(ob, vqmovn_u16(vcombine_u16(q16, q16)));
        std::memcpy(out + j, ob, static_cast<size_t>(len));
      }
    } else {
      float* out = static_cast<float*>(ep.c) + r * ep.ldc + col0;
      for (int j = 0; j < n; j += 4) {
        const int len = std::min(4, n - j);
        float32x4_t v = vmulq_f32(vcvtq_f32_s32(vaddq_s32(vld1q_s32(a + j), off)), sc);
        v = vaddq_f32(v, bi);
        if (ep.relu) v = vmaxq_f32(v, vdupq_n_f32(0.f));
        float ob[4];
        vst1q_f32(ob, v);
        std::memcpy(out + j, ob, static_cast<size_t>(len) * sizeof(float));
      }
    }
  }
}

// The linear form's epilogue: correction, scale and bias per column.
void tile_epilogue_cols(const int32_t* acc, int acc_ld, const int32_t* col_offset, int64_t row0, int64_t col0, int m,
                        int n, const QgemmEpilogue& ep) {
  const float32x4_t lo = vdupq_n_f32(static_cast<float>(ep.out_min - ep.out_zp));
  const float32x4_t hi = vdupq_n_f32(static_cast<float>(ep.out_max - ep.out_zp));
  const int32x4_t zp = vdupq_n_s32(ep.out_zp), rzp = vdupq_n_s32(ep.res_zp);
  const float32x4_t rs = vdupq_n_f32(ep.res_scale);
  for (int j = 0; j < n; j += 4) {
    const int len = std::min(4, n - j);
    float sb[4] = {}, bb[4] = {};
    std::memcpy(sb, ep.scale + col0 + j, static_cast<size_t>(len) * sizeof(float));
    if (ep.bias != nullptr) std::memcpy(bb, ep.bias + col0 + j, static_cast<size_t>(len) * sizeof(float));
    const float32x4_t sc = vld1q_f32(sb), bi = vld1q_f32(bb);
    const int32x4_t off = vld1q_s32(col_offset + j);
    for (int i = 0; i < m; ++i) {
      const int64_t r = row0 + i;
      float32x4_t v = vmulq_f32(vcvtq_f32_s32(vaddq_s32(vld1q_s32(acc + static_cast<int64_t>(i) * acc_ld + j), off)), sc);
      v = vaddq_f32(v, bi);
      if (ep.out == QOutType::kU8) {
        if (ep.residual != nullptr) {
          uint8_t rb[8] = {};
          std::memcpy(rb, ep.residual + r * ep.ld_residual + col0 + j, static_cast<size_t>(len));
          const int32x4_t ri = vreinterpretq_s32_u32(vmovl_u16(vget_low_u16(vmovl_u8(vld1_u8(rb)))));
          v = vaddq_f32(v, vmulq_f32(vcvtq_f32_s32(vsubq_s32(ri, rzp)), rs));
        }
        v = vminq_f32(vmaxq_f32(v, lo), hi);
        const uint16x4_t q16 = vqmovun_s32(vaddq_s32(vcvtnq_s32_f32(v), zp));
        uint8_t ob[8];
        vst1_u8(ob, vqmovn_u16(vcombine_u16(q16, q16)));
        std::memcpy(static_cast<uint8_t*>(ep.c) + r * ep.ldc + col0 + j, ob, static_cast<size_t>(len));
      } else {
        if (ep.relu) v = vmaxq_f32(v, vdupq_n_f32(0.f));
        float ob[4];
        vst1q_f32(ob, v);
        std::memcpy(static_cast<float*>(ep.c) + r * ep.ldc + col0 + j, ob, static_cast<size_t>(len) * sizeof(float));
      }
    }
  }
}

}  // namespace
}  // namespace synet
