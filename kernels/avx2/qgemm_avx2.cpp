// INT8 GEMM micro-kernel of the avx2 set without AVX-VNNI
// (kernels/common/qgemm_x86_impl.h): qgemm_u8s8_4x16__avx2, pmaddwd on the
// even / odd bytes of B. 8 ymm accumulators + 4 B halves + 2 broadcasts fit
// the 16 registers.
#include "common/qgemm.h"
#include "common/qgemm_x86_impl.h"

namespace synet {

const QgemmUkernel& qgemm_ukernel_avx2() {
  static const QgemmUkernel uk{ukernel_madd<4, 2>, tile_epilogue, 4, 16, QgemmALayout::kS16x4, 0,
                               "qgemm_u8s8_4x16__avx2", ukernel_madd<4, 2, true>, tile_epilogue_cols};
  return uk;
}

}  // namespace synet
