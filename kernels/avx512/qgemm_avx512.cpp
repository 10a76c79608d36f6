// INT8 GEMM micro-kernels of the avx512 set (kernels/common/qgemm_x86_impl.h).
// qgemm_u8s8_8x48__avx512vnni: 24 zmm accumulators, 3 B loads and 8 weight
// broadcasts per 4-k group feed 24 vpdpbusd, so the two dot-product pipes,
// not the loads, set the pace (the FP32 8x48 tile's shape, for the same
// reasons). qgemm_u8s8_8x32__avx512bw, for AVX-512 CPUs without VNNI: the
// pmaddwd form needs two more registers per B vector (even / odd bytes), so
// the tile is narrower.
#include "common/qgemm.h"
#include "common/qgemm_x86_impl.h"

namespace synet {

const QgemmUkernel& qgemm_ukernel_avx512_vnni() {
  static const QgemmUkernel uk{ukernel_dot<8, 3>, tile_epilogue, 8, 48, QgemmALayout::kS8x4, 0,
                               "qgemm_u8s8_8x48__avx512vnni", ukernel_dot<8, 3, true>, tile_epilogue_cols,
                               qgemm_window_pack_avx512(),  ukernel_dot<8, 1>, 16};
  return uk;
}

const QgemmUkernel& qgemm_ukernel_avx512bw() {
  static const QgemmUkernel uk{ukernel_madd<8, 2>, tile_epilogue, 8, 32, QgemmALayout::kS16x4, 0,
                               "qgemm_u8s8_8x32__avx512bw", ukernel_madd<8, 2, true>, tile_epilogue_cols,
                               qgemm_window_pack_avx512(),  ukernel_madd<8, 1>, 16};
  return uk;
}

}  // namespace synet
