// INT8 GEMM micro-kernel of the avx2 set on CPUs with AVX-VNNI (VEX-encoded
// vpdpbusd; this file alone is built with -mavxvnni and is only called when
// CpuFeatures::has_avx_vnni): qgemm_u8s8_6x16__avxvnni, 12 ymm accumulators,
// 2 B loads and 6 broadcasts per 4-k group.
#include "common/qgemm.h"
#include "common/qgemm_x86_impl.h"

namespace synet {

const QgemmUkernel& qgemm_ukernel_avx_vnni() {
  static const QgemmUkernel uk{ukernel_dot<6, 2>, tile_epilogue, 6, 16, QgemmALayout::kS8x4, 0,
                               "qgemm_u8s8_6x16__avxvnni", ukernel_dot<6, 2, true>, tile_epilogue_cols};
  return uk;
}

}  // namespace synet
