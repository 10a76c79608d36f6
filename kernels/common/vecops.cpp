// Dispatch of the VecOps tables and the portable (1-lane) build, which the
// tests compare like any other set and which stands in for a set this
// binary does not carry.
#include "common/vecops.h"

#include "common/vecops_table_impl.h"

namespace synet {

const VecOps& vec_ops_portable() {
  static const VecOps t = make_vec_ops("portable");
  return t;
}

const VecOps* vec_ops(IsaLevel isa) {
  switch (isa) {
    case IsaLevel::kScalar: return nullptr;
#if defined(SYNET_HAVE_X86_KERNELS)
    case IsaLevel::kAvx512: return &vec_ops_avx512();
    case IsaLevel::kAvx2: return &vec_ops_avx2();
#endif
#if defined(SYNET_HAVE_NEON_KERNELS)
    case IsaLevel::kNeon: return &vec_ops_neon();
#endif
    default: return &vec_ops_portable();
  }
}

}  // namespace synet
