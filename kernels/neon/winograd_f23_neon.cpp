// Winograd F(2x2,3x3) transforms built with this directory's ISA flags.
#include "common/winograd_f23_impl.h"

namespace synet {

const Wino23Transforms& winograd_f23_transforms_neon() {
  static const Wino23Transforms t{wino23_input, wino23_output, "winograd_f23__neon"};
  return t;
}

}  // namespace synet
