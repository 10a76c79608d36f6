// Transcendental helpers on VecF (kernels/common/vec.h) for the vectorised
// activations: erf, tanh, sigmoid and exact-form GELU. Same anonymous
// namespace rule as vec.h: every per-ISA translation unit gets its own copy.
//
// The polynomials were fitted for this file (Chebyshev-node interpolation in
// long double, coefficients rounded to float, then every float in the range
// checked against the libm value in double):
//   verf:  |x| < 1      erf(x) = x * P(x^2), P degree 5 (relative error ~1.7e-7);
//          1 <= |x|     erf(x) = 1 - e^(-x^2) * Q(|x| - 2.46), Q degree 9 on [1, 3.92]
//                       (Q ~ erfc(x) e^(x^2), smooth there); |x| >= 3.92 gives +-1.
//          max |error| vs std::erf about 1.4e-7 (tests bound it by 3e-7).
//   verf_rational (GELU only): erf(x) = x P(x^2) / Q(x^2), P and Q degree 5,
//          |x| clamped to 3.92 and the result to [-1, 1], so erf(+-3.92) and
//          beyond are +-1 exactly. Fitted by scripts/fit_erf_rational.py
//          (Lawson-weighted least squares in double: 1.6e-8; then the float
//          coefficients moved by ulps against float evaluation with FMA):
//          max |error| 3.0e-7 on a dense grid, against verf's 1.4e-7, for
//          17 vector operations instead of ~45 (2.4x faster, AVX-512).
//   vtanh: |x| < 0.8    tanh(x) = x + x^3 * P(x^2), P degree 5 (relative ~9e-8);
//          |x| >= 0.8   tanh(x) = 1 - 2 / (e^(2|x|) + 1); |x| >= 9 gives +-1.
//          max |error| about 1e-7 (tests bound it by 3e-7).
// Both branches are computed for all lanes and selected, so there are no
// per-lane branches. NaN propagates: clamps pass the constant first (vec.h).
// Signed zero is not kept (erf(-0) and tanh(-0) give +0).
#pragma once

#include "common/vec.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): see vec.h

inline VecF vneg(VecF x) { return x * VecF::set1(-1.f); }  // exact, keeps NaN
inline VecF vabs(VecF x) { return vmax(x, vneg(x)); }
// r with the sign of x (r >= 0 or NaN).
inline VecF with_sign_of(VecF x, VecF r) { return select_lt(x, VecF::zero(), vneg(r), r); }

inline VecF verf(VecF x) {
  const VecF a = vmin(VecF::set1(3.92f), vabs(x));
  const VecF u = a * a;
  VecF p = VecF::set1(-5.648059887e-04f);
  p = fmadd(p, u, VecF::set1(4.921761807e-03f));
  p = fmadd(p, u, VecF::set1(-2.671505511e-02f));
  p = fmadd(p, u, VecF::set1(1.128031686e-01f));
  p = fmadd(p, u, VecF::set1(-3.761234283e-01f));
  p = fmadd(p, u, VecF::set1(1.128379107e+00f));
  const VecF small = a * p;
  const VecF t = a - VecF::set1(2.46f);
  VecF q = VecF::set1(-6.714045867e-06f);
  q = fmadd(q, t, VecF::set1(2.569676872e-05f));
  q = fmadd(q, t, VecF::set1(-6.016340558e-05f));
  q = fmadd(q, t, VecF::set1(2.119885175e-04f));
  q = fmadd(q, t, VecF::set1(-7.894583978e-04f));
  q = fmadd(q, t, VecF::set1(2.631710144e-03f));
  q = fmadd(q, t, VecF::set1(-8.407447487e-03f));
  q = fmadd(q, t, VecF::set1(2.591889910e-02f));
  q = fmadd(q, t, VecF::set1(-7.638146728e-02f));
  q = fmadd(q, t, VecF::set1(2.138208151e-01f));
  const VecF big = VecF::set1(1.f) - vexp(vneg(u)) * q;
  return with_sign_of(x, select_lt(a, VecF::set1(1.f), small, big));
}

inline VecF vtanh(VecF x) {
  const VecF a = vmin(VecF::set1(9.f), vabs(x));
  const VecF u = a * a;
  VecF p = VecF::set1(1.762877218e-03f);
  p = fmadd(p, u, VecF::set1(-7.734463084e-03f));
  p = fmadd(p, u, VecF::set1(2.152135596e-02f));
  p = fmadd(p, u, VecF::set1(-5.391799286e-02f));
  p = fmadd(p, u, VecF::set1(1.333306283e-01f));
  p = fmadd(p, u, VecF::set1(-3.333333135e-01f));
  const VecF small = fmadd(a * u, p, a);
  const VecF big = VecF::set1(1.f) - VecF::set1(2.f) / (vexp(a + a) + VecF::set1(1.f));
  return with_sign_of(x, select_lt(a, VecF::set1(0.8f), small, big));
}

// 1 / (1 + e^-x): vexp's clamp keeps the far tails finite (~3e-39 and 1).
inline VecF vsigmoid(VecF x) { return VecF::set1(1.f) / (VecF::set1(1.f) + vexp(vneg(x))); }

// One rational instead of verf's two branches and an exp. Its larger error
// (3.0e-7) reaches GELU scaled by x / 2 (gelu_vec_test's bound), and GELU is
// the costliest op outside the GEMMs in a ViT (12 x 197 x 3072 values).
inline VecF verf_rational(VecF x) {
  const VecF c = VecF::set1(3.92f), one = VecF::set1(1.f);
  const VecF t = vmin(c, vmax(vneg(c), x));  // constants first: NaN passes
  const VecF u = t * t;
  VecF p = VecF::set1(2.034733825e-06f);
  p = fmadd(p, u, VecF::set1(2.874787315e-04f));
  p = fmadd(p, u, VecF::set1(3.868313041e-03f));
  p = fmadd(p, u, VecF::set1(5.306044221e-02f));
  p = fmadd(p, u, VecF::set1(1.927637458e-01f));
  p = fmadd(p, u, VecF::set1(1.128378987e+00f));
  VecF q = VecF::set1(3.807059329e-05f);
  q = fmadd(q, u, VecF::set1(1.188110909e-03f));
  q = fmadd(q, u, VecF::set1(1.517226920e-02f));
  q = fmadd(q, u, VecF::set1(1.150844842e-01f));
  q = fmadd(q, u, VecF::set1(5.041641593e-01f));
  q = fmadd(q, u, one);
  return vmin(one, vmax(vneg(one), (t * p) / q));
}

// 0.5 x (1 + erf(x / sqrt 2)), in the reference's order of operations.
inline VecF vgelu(VecF x) {
  const VecF e = verf_rational(x * VecF::set1(0.70710678118654752440f));
  return (VecF::set1(0.5f) * x) * (VecF::set1(1.f) + e);
}

}  // namespace
}  // namespace synet
