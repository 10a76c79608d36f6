// Winograd F(4x4,3x3) transforms built with this directory's ISA flags.
#include "common/winograd_f43_impl.h"

namespace synet {

const WinoTransforms& winograd_f43_transforms_avx512() {
  static const WinoTransforms t{wino_input, wino_output, "winograd_f43__avx512"};
  return t;
}

}  // namespace synet
