// Winograd F(4x4,3x3) transforms built with this directory's ISA flags.
#include "common/winograd_f43_impl.h"

namespace synet {

const WinoTransforms& winograd_f43_transforms_neon() {
  static const WinoTransforms t{wino_input, wino_output, "winograd_f43__neon"};
  return t;
}

}  // namespace synet
