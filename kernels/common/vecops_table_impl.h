// Builds the VecOps table from the kernels in vecops_impl.h and
// vecops_spatial_impl.h. Included once by each per-ISA file
// (kernels/<isa>/vecops_<isa>.cpp) and by the portable build in
// kernels/common/vecops.cpp; anonymous namespace as in vec.h.
#pragma once

// GCC 12 reports -W(maybe-)uninitialized inside the AVX-512 intrinsics that
// vec.h's round_nearest / pow2i / reduce_* expand to (their `__Y = __Y`
// placeholder sources, which the instructions never read). The state is
// tracked by source location, so it is set around the first inclusion of
// immintrin.h and covers those headers' lines only.
#pragma GCC diagnostic push
#if !defined(__clang__)  // GCC's warning group; clang has none of that name
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#pragma GCC diagnostic ignored "-Wuninitialized"
#include "common/vec.h"
#pragma GCC diagnostic pop

#include "common/vecops_impl.h"
#include "common/vecops_spatial_impl.h"
#include "common/vecops_transpose_impl.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

// The table every per-ISA file exports.
inline VecOps make_vec_ops(const char* isa) {
  VecOps t;
  t.isa = isa;
  t.layernorm_rows = layernorm_rows_impl;
  t.softmax_rows = softmax_rows_impl;
  t.gelu = gelu_impl;
  t.unary = unary_impl;
  t.clip = clip_impl;
  t.binary = binary_impl;
  t.sum = sum_impl;
  t.maxpool_rows = maxpool_rows_impl;
  t.avgpool_rows = avgpool_rows_impl;
  t.resize_hlerp = resize_hlerp_impl;
  t.resize_vlerp = resize_vlerp_impl;
  t.resize_gather = resize_gather_impl;
  t.quantize_u8 = quantize_impl<uint8_t>;
  t.quantize_s8 = quantize_impl<int8_t>;
  t.dequantize_u8 = dequantize_impl<uint8_t>;
  t.dequantize_s8 = dequantize_impl<int8_t>;
  t.transpose_act = transpose_act_impl;
  t.copy_even = copy_even_impl;
  return t;
}

}  // namespace
}  // namespace synet
