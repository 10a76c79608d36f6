// The convolutions' fused activations on VecF, in one place for every kernel
// that applies them to vectors (depthwise rows, the pixel-major transpose,
// Winograd's output transform). Same float operations as the scalar
// sgemm_activate where the results can differ only by NaN handling. Same
// anonymous-namespace rule as vec.h.
#pragma once

#include "common/vec.h"
#include "ref/conv_ref.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

inline VecF conv_activate(VecF v, ConvActivation act, float lo, float hi) {
  switch (act) {
    case ConvActivation::kNone: return v;
    case ConvActivation::kRelu: return vmax(v, VecF::zero());
    case ConvActivation::kClip: return vmin(vmax(v, VecF::set1(lo)), VecF::set1(hi));
    case ConvActivation::kHardSwish: {
      const VecF t = vmin(vmax(v + VecF::set1(3.f), VecF::zero()), VecF::set1(6.f));
      return (v * t) / VecF::set1(6.f);
    }
  }
  return v;
}

}  // namespace
}  // namespace synet
