// 2^x for x <= 0 over VecF, as an online softmax needs it (scores pre-scaled
// by log2(e), arguments s - max <= 0); kept beside vec.h with the same
// anonymous-namespace rule (see vec.h).
//
// x = n + r with n = round(x), r in [-1/2, 1/2]; 2^r by a degree-5 fit
// (relative error 2.3e-7, about 4 ulp, evaluated in float); then 2^n. On
// AVX-512 vscalefps applies 2^n in one instruction and underflows to 0
// correctly; elsewhere pow2i builds 2^n from the exponent bits, so x is first
// clamped to -126 (the result is then 2^-126, not 0, which next to the row
// maximum's 1 changes nothing). x = -inf is allowed (masked-out keys).
#pragma once

#include "common/vec.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

inline VecF exp2_nonpos(VecF x) {
#if defined(SYNET_VEC_AVX512)
  x = vmax(x, VecF::set1(-150.f));  // -inf - round(-inf) would be NaN
#else
  x = vmax(x, VecF::set1(-126.f));
#endif
  const VecF n = round_nearest(x);
  const VecF r = x - n;
  VecF p = VecF::set1(1.327646896e-3f);
  p = fmadd(p, r, VecF::set1(9.675541893e-3f));
  p = fmadd(p, r, VecF::set1(5.550713465e-2f));
  p = fmadd(p, r, VecF::set1(2.402212024e-1f));
  p = fmadd(p, r, VecF::set1(6.931469440e-1f));
  p = fmadd(p, r, VecF::set1(1.000000119f));
#if defined(SYNET_VEC_AVX512)
  return {_mm512_scalef_ps(p.v, n.v)};
#else
  return p * pow2i(n);
#endif
}

}  // namespace
}  // namespace synet
