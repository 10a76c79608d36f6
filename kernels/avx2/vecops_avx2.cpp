// LayerNorm / Softmax / GELU / unary / binary / pooling / Resize kernels
// built with this directory's ISA flags (common/vecops_table_impl.h).
#include "common/vecops_table_impl.h"

namespace synet {

const VecOps& vec_ops_avx2() {
  static const VecOps t = make_vec_ops("avx2");
  return t;
}

}  // namespace synet
