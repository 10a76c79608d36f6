// Row and pointwise kernels of the VecOps table (vecops.h), written once over
// VecF and compiled per kernel set (anonymous namespace: see vec.h).
//
// Loops take whole vectors and finish the tail (n % kLanes elements) with
// load_n / store_n, which touch nothing past the end, so no kernel reads or
// writes outside its rows. Sums keep four vector accumulators (ILP across
// the FP add latency) combined in a fixed order: the result depends only on
// the row, not on which thread runs it.
#pragma once

#include <cmath>
#include <cstdint>
#include <type_traits>

#include "common/vec.h"
#include "common/vec_math.h"
#include "common/vecops.h"

namespace synet {
namespace {  // NOLINT(google-build-namespaces): per-ISA copies, see vec.h

constexpr int kL = VecF::kLanes;

inline int tail_of(int64_t n, int64_t i) { return static_cast<int>(n - i); }

// Applies f to [0, n) vector by vector; f maps VecF -> VecF.
template <class F>
inline void map_vec(const float* x, float* y, int64_t n, F f) {
  int64_t i = 0;
  for (; i + kL <= n; i += kL) f(VecF::load(x + i)).store(y + i);
  if (i < n) f(VecF::load_n(x + i, tail_of(n, i))).store_n(y + i, tail_of(n, i));
}

inline float sum_impl(const float* x, int64_t n) {
  VecF a0 = VecF::zero(), a1 = a0, a2 = a0, a3 = a0;
  int64_t i = 0;
  for (; i + 4 * kL <= n; i += 4 * kL) {
    a0 = a0 + VecF::load(x + i);
    a1 = a1 + VecF::load(x + i + kL);
    a2 = a2 + VecF::load(x + i + 2 * kL);
    a3 = a3 + VecF::load(x + i + 3 * kL);
  }
  for (; i + kL <= n; i += kL) a0 = a0 + VecF::load(x + i);
  if (i < n) a1 = a1 + VecF::load_n(x + i, tail_of(n, i));
  return reduce_add((a0 + a1) + (a2 + a3));
}

// Sums of d = x - m and of d^2 (m: the first-pass mean). Tail lanes past n
// are left out (load_n gives 0, not m).
inline void sum_dev(const float* x, int64_t n, float m, float* s1, float* s2) {
  const VecF mv = VecF::set1(m);
  VecF d0 = VecF::zero(), d1 = d0, q0 = d0, q1 = d0;
  int64_t i = 0;
  for (; i + 2 * kL <= n; i += 2 * kL) {
    const VecF a = VecF::load(x + i) - mv, b = VecF::load(x + i + kL) - mv;
    d0 = d0 + a;
    d1 = d1 + b;
    q0 = fmadd(a, a, q0);
    q1 = fmadd(b, b, q1);
  }
  for (; i + kL <= n; i += kL) {
    const VecF a = VecF::load(x + i) - mv;
    d0 = d0 + a;
    q0 = fmadd(a, a, q0);
  }
  float sd = reduce_add(d0 + d1), sq = reduce_add(q0 + q1);
  for (; i < n; ++i) {
    const float d = x[i] - m;
    sd += d;
    sq += d * d;
  }
  *s1 = sd;
  *s2 = sq;
}

// Two passes over a row that stays in L1 (768 floats in ViT): a first mean
// m, then sums of d = x - m and d^2, which give the corrected mean m + S1/n
// and variance (S2 - S1^2/n)/n (the corrected two-pass algorithm: no
// E[x^2] - mean^2 cancellation, and m's float rounding is taken back out,
// which matters for rows far from zero); then one fused
// (x - mean) * inv * scale + bias pass in the reference's order.
void layernorm_rows_impl(const LayerNormParams& p, const float* x, const float* scale, const float* bias, float* y,
                         int64_t r0, int64_t r1) {
  const int64_t n = p.norm;
  const float inv_n = n > 0 ? 1.f / static_cast<float>(n) : 0.f;
  for (int64_t r = r0; r < r1; ++r) {
    const float* xr = x + r * n;
    float* yr = y + r * n;
    const float m = sum_impl(xr, n) * inv_n;
    float s1 = 0.f, s2 = 0.f;
    sum_dev(xr, n, m, &s1, &s2);
    const float mean = m + s1 * inv_n;
    const float var = std::fmax(0.f, (s2 - s1 * s1 * inv_n) * inv_n);
    const float inv = 1.f / std::sqrt(var + p.epsilon);
    const VecF mv = VecF::set1(mean), iv = VecF::set1(inv);
    int64_t i = 0;
    if (bias != nullptr) {
      for (; i + kL <= n; i += kL)
        (((VecF::load(xr + i) - mv) * iv) * VecF::load(scale + i) + VecF::load(bias + i)).store(yr + i);
      if (i < n) {
        const int t = tail_of(n, i);
        (((VecF::load_n(xr + i, t) - mv) * iv) * VecF::load_n(scale + i, t) + VecF::load_n(bias + i, t))
            .store_n(yr + i, t);
      }
    } else {
      for (; i + kL <= n; i += kL) (((VecF::load(xr + i) - mv) * iv) * VecF::load(scale + i)).store(yr + i);
      if (i < n) {
        const int t = tail_of(n, i);
        (((VecF::load_n(xr + i, t) - mv) * iv) * VecF::load_n(scale + i, t)).store_n(yr + i, t);
      }
    }
  }
}

inline float row_max(const float* x, int64_t n) {
  const VecF ninf = VecF::set1(-INFINITY);
  VecF m0 = ninf, m1 = ninf;
  int64_t i = 0;
  for (; i + 2 * kL <= n; i += 2 * kL) {
    m0 = vmax(m0, VecF::load(x + i));
    m1 = vmax(m1, VecF::load(x + i + kL));
  }
  for (; i + kL <= n; i += kL) m0 = vmax(m0, VecF::load(x + i));
  float m = reduce_max(vmax(m0, m1));
  for (; i < n; ++i) m = x[i] > m ? x[i] : m;
  return m;
}

// max, then e = exp(x - max) stored while summing, then scale by 1/sum (as
// the reference does). A NaN anywhere makes the sum, so the row, NaN.
void softmax_rows_impl(const float* x, float* y, int64_t dim, int64_t r0, int64_t r1) {
  for (int64_t r = r0; r < r1; ++r) {
    const float* xr = x + r * dim;
    float* yr = y + r * dim;
    const VecF mv = VecF::set1(row_max(xr, dim));
    VecF s0 = VecF::zero(), s1 = s0;
    int64_t i = 0;
    for (; i + 2 * kL <= dim; i += 2 * kL) {
      const VecF e0 = vexp(VecF::load(xr + i) - mv), e1 = vexp(VecF::load(xr + i + kL) - mv);
      e0.store(yr + i);
      e1.store(yr + i + kL);
      s0 = s0 + e0;
      s1 = s1 + e1;
    }
    for (; i + kL <= dim; i += kL) {
      const VecF e = vexp(VecF::load(xr + i) - mv);
      e.store(yr + i);
      s0 = s0 + e;
    }
    if (i < dim) {
      const int t = tail_of(dim, i);
      // exp of the zero-filled lanes is not 0: reload only the stored ones.
      vexp(VecF::load_n(xr + i, t) - mv).store_n(yr + i, t);
      s1 = s1 + VecF::load_n(yr + i, t);
    }
    const VecF inv = VecF::set1(1.f / reduce_add(s0 + s1));
    map_vec(yr, yr, dim, [inv](VecF v) { return v * inv; });
  }
}

void gelu_impl(const float* x, float* y, int64_t n) { map_vec(x, y, n, [](VecF v) { return vgelu(v); }); }

void unary_impl(ref::UnaryOp op, const ref::UnaryParams& p, const float* x, float* y, int64_t n) {
  const VecF zero = VecF::zero(), one = VecF::set1(1.f);
  switch (op) {
    // Constant first in vmax/vmin: NaN passes through, as in the reference.
    case ref::UnaryOp::kRelu: map_vec(x, y, n, [zero](VecF v) { return vmax(zero, v); }); return;
    case ref::UnaryOp::kSigmoid: map_vec(x, y, n, [](VecF v) { return vsigmoid(v); }); return;
    case ref::UnaryOp::kHardSigmoid: {
      const VecF a = VecF::set1(p.alpha), b = VecF::set1(p.beta);
      map_vec(x, y, n, [=](VecF v) { return vmin(one, vmax(zero, a * v + b)); });
      return;
    }
    case ref::UnaryOp::kHardSwish: {
      const VecF sixth = VecF::set1(1.f / 6.f), half = VecF::set1(0.5f);
      map_vec(x, y, n, [=](VecF v) { return v * vmin(one, vmax(zero, v * sixth + half)); });
      return;
    }
    case ref::UnaryOp::kErf: map_vec(x, y, n, [](VecF v) { return verf(v); }); return;
    case ref::UnaryOp::kNeg: map_vec(x, y, n, [](VecF v) { return vneg(v); }); return;
    case ref::UnaryOp::kTanh: map_vec(x, y, n, [](VecF v) { return vtanh(v); }); return;
    case ref::UnaryOp::kSqrt:
    case ref::UnaryOp::kExp: break;  // not vectorised (vecops.h); callers never pass them
  }
}

void clip_impl(const float* x, float* y, int64_t n, float lo, float hi) {
  const VecF l = VecF::set1(lo), h = VecF::set1(hi);
  map_vec(x, y, n, [=](VecF v) { return vmin(h, vmax(l, v)); });
}

// QuantizeLinear: q = clamp(nearbyint(x / scale) + zp, lo, hi), NaN -> zp;
// the reference's float operations in its order (ref/quantize_ref.cpp).
// VecOps::copy_even. A plain loop with no aliasing: each kernel set's flags
// vectorise it (AVX-512: two loads and one vpermt2ps per 16 floats; the
// baseline x86-64 build, the portable table's, 4 per shufps), and GCC
// peels the last group rather than read past src[2n-2].
void copy_even_impl(const float* __restrict src, float* __restrict dst, int64_t n) {
  for (int64_t t = 0; t < n; ++t) dst[t] = src[2 * t];
}

template <class Q>
void quantize_impl(const float* x, Q* q, int64_t n, float scale, int32_t zp) {
  constexpr float lo = std::is_signed_v<Q> ? -128.f : 0.f, hi = std::is_signed_v<Q> ? 127.f : 255.f;
  const VecF s = VecF::set1(scale), z = VecF::set1(static_cast<float>(zp)), l = VecF::set1(lo), h = VecF::set1(hi);
  auto level = [=](VecF v) { return vmin(h, vmax(l, round_nearest(nan_to_zero(v / s)) + z)); };
  int64_t i = 0;
  for (; i + kL <= n; i += kL) store_levels_n(level(VecF::load(x + i)), q + i, kL);
  if (i < n) store_levels_n(level(VecF::load_n(x + i, tail_of(n, i))), q + i, tail_of(n, i));
}

// DequantizeLinear: x = (q - zp) * scale. q - zp is computed in float, which
// is exact for 8-bit levels, so it equals the reference's int32 difference.
template <class Q>
void dequantize_impl(const Q* q, float* x, int64_t n, float scale, int32_t zp) {
  const VecF s = VecF::set1(scale), z = VecF::set1(static_cast<float>(zp));
  int64_t i = 0;
  for (; i + kL <= n; i += kL) ((load_levels_n(q + i, kL) - z) * s).store(x + i);
  if (i < n) ((load_levels_n(q + i, tail_of(n, i)) - z) * s).store_n(x + i, tail_of(n, i));
}

template <class F>
inline void binary_span(const float* a, int64_t sa, const float* b, int64_t sb, float* y, int64_t n, F f) {
  int64_t i = 0;
  if (sa == 1 && sb == 1) {
    for (; i + kL <= n; i += kL) f(VecF::load(a + i), VecF::load(b + i)).store(y + i);
    if (i < n) f(VecF::load_n(a + i, tail_of(n, i)), VecF::load_n(b + i, tail_of(n, i))).store_n(y + i, tail_of(n, i));
  } else if (sa == 1 && sb == 0) {
    const VecF bv = VecF::set1(b[0]);
    for (; i + kL <= n; i += kL) f(VecF::load(a + i), bv).store(y + i);
    if (i < n) f(VecF::load_n(a + i, tail_of(n, i)), bv).store_n(y + i, tail_of(n, i));
  } else if (sa == 0 && sb == 1) {
    const VecF av = VecF::set1(a[0]);
    for (; i + kL <= n; i += kL) f(av, VecF::load(b + i)).store(y + i);
    if (i < n) f(av, VecF::load_n(b + i, tail_of(n, i))).store_n(y + i, tail_of(n, i));
  } else {
    // Both 0: a scalar op a scalar (BroadcastPlan's inner strides are only
    // ever 0 or 1). Lane by lane, which serves any stride.
    for (; i < n; ++i) f(VecF::set1(a[i * sa]), VecF::set1(b[i * sb])).store_n(y + i, 1);
  }
}

void binary_impl(ref::BinaryOp op, const float* a, int64_t sa, const float* b, int64_t sb, float* y, int64_t n) {
  switch (op) {
    case ref::BinaryOp::kAdd: binary_span(a, sa, b, sb, y, n, [](VecF u, VecF v) { return u + v; }); return;
    case ref::BinaryOp::kSub: binary_span(a, sa, b, sb, y, n, [](VecF u, VecF v) { return u - v; }); return;
    case ref::BinaryOp::kMul: binary_span(a, sa, b, sb, y, n, [](VecF u, VecF v) { return u * v; }); return;
    case ref::BinaryOp::kDiv: binary_span(a, sa, b, sb, y, n, [](VecF u, VecF v) { return u / v; }); return;
    case ref::BinaryOp::kPow:
    case ref::BinaryOp::kEqual: break;  // not vectorised (vecops.h)
  }
}

}  // namespace
}  // namespace synet
