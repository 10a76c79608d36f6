#include "ref/elementwise_ref.h"

#include <cmath>
#include <type_traits>

namespace synet::ref {

namespace {

template <class T>
using Unsigned = std::make_unsigned_t<T>;

template <class T>
T wrap_add(T a, T b) {
  if constexpr (std::is_integral_v<T>) return static_cast<T>(static_cast<Unsigned<T>>(a) + static_cast<Unsigned<T>>(b));
  else return a + b;
}
template <class T>
T wrap_sub(T a, T b) {
  if constexpr (std::is_integral_v<T>) return static_cast<T>(static_cast<Unsigned<T>>(a) - static_cast<Unsigned<T>>(b));
  else return a - b;
}
template <class T>
T wrap_mul(T a, T b) {
  if constexpr (std::is_integral_v<T>) return static_cast<T>(static_cast<Unsigned<T>>(a) * static_cast<Unsigned<T>>(b));
  else return a * b;
}
// Divisors are pre-checked for zero; MIN / -1 is the only other trap.
template <class T>
T safe_div(T a, T b) {
  if constexpr (std::is_integral_v<T>) {
    if (b == -1) return static_cast<T>(Unsigned<T>{0} - static_cast<Unsigned<T>>(a));
    return static_cast<T>(a / b);
  } else {
    return a / b;
  }
}

// One contiguous run: the stride-1/stride-0 cases are separate loops so each
// one vectorizes.
template <class A, class B, class O, class F>
inline void run_span(const A* a, int64_t sa, const B* b, int64_t sb, O* o, int64_t n, F f) {
  if (sa == 1 && sb == 1) {
    for (int64_t i = 0; i < n; ++i) o[i] = f(a[i], b[i]);
  } else if (sa == 1 && sb == 0) {
    const B bv = b[0];
    for (int64_t i = 0; i < n; ++i) o[i] = f(a[i], bv);
  } else if (sa == 0 && sb == 1) {
    const A av = a[0];
    for (int64_t i = 0; i < n; ++i) o[i] = f(av, b[i]);
  } else {
    for (int64_t i = 0; i < n; ++i) o[i] = f(a[i * sa], b[i * sb]);
  }
}

template <class A, class B, class O, class F>
void apply(const BroadcastPlan& p, const void* a, const void* b, void* out, ThreadPool* pool, F f) {
  const A* pa = static_cast<const A*>(a);
  const B* pb = static_cast<const B*>(b);
  O* po = static_cast<O*>(out);
  const size_t inner = static_cast<size_t>(p.rank - 1);
  const int64_t sa = p.strides[0][inner], sb = p.strides[1][inner];
  broadcast_for_each(p, pool, [&](int64_t o, const int64_t* offs, int64_t n) {
    run_span(pa + offs[0], sa, pb + offs[1], sb, po + o, n, f);
  });
}

template <class T>
bool any_zero(const void* b, int64_t n) {
  const T* p = static_cast<const T*>(b);
  bool z = false;
  for (int64_t i = 0; i < n; ++i) z |= (p[i] == 0);
  return z;
}

template <class T>
Status arith(BinaryOp op, const BroadcastPlan& p, const void* a, const void* b, int64_t b_numel, void* out,
             ThreadPool* pool) {
  switch (op) {
    case BinaryOp::kAdd: apply<T, T, T>(p, a, b, out, pool, [](T x, T y) { return wrap_add(x, y); }); return {};
    case BinaryOp::kSub: apply<T, T, T>(p, a, b, out, pool, [](T x, T y) { return wrap_sub(x, y); }); return {};
    case BinaryOp::kMul: apply<T, T, T>(p, a, b, out, pool, [](T x, T y) { return wrap_mul(x, y); }); return {};
    case BinaryOp::kDiv:
      if constexpr (std::is_integral_v<T>) {
        if (any_zero<T>(b, b_numel))
          return RuntimeError("integer division by zero: the divisor (input 1) contains a 0 element");
      }
      apply<T, T, T>(p, a, b, out, pool, [](T x, T y) { return safe_div(x, y); });
      return {};
    case BinaryOp::kEqual:
      apply<T, T, uint8_t>(p, a, b, out, pool, [](T x, T y) { return static_cast<uint8_t>(x == y); });
      return {};
    case BinaryOp::kPow: break;
  }
  return Internal("binary_ref: unexpected op/dtype combination");
}

}  // namespace

Status binary_ref(BinaryOp op, DType a_type, DType b_type, const BroadcastPlan& plan, const void* a, const void* b,
                  int64_t b_numel, void* out, ThreadPool* pool) {
  if (op == BinaryOp::kPow) {
    if (a_type != DType::kFloat32) return Internal("binary_ref: Pow base must be float32");
    switch (b_type) {
      case DType::kFloat32:
        apply<float, float, float>(plan, a, b, out, pool, [](float x, float y) { return std::pow(x, y); });
        return {};
      case DType::kInt64:
        apply<float, int64_t, float>(plan, a, b, out, pool, [](float x, int64_t y) {
          return static_cast<float>(std::pow(static_cast<double>(x), static_cast<double>(y)));
        });
        return {};
      case DType::kInt32:
        apply<float, int32_t, float>(plan, a, b, out, pool, [](float x, int32_t y) {
          return static_cast<float>(std::pow(static_cast<double>(x), static_cast<double>(y)));
        });
        return {};
      default: return Internal("binary_ref: unsupported Pow exponent dtype");
    }
  }
  if (a_type != b_type) return Internal("binary_ref: operand dtypes differ");
  switch (a_type) {
    case DType::kFloat32: return arith<float>(op, plan, a, b, b_numel, out, pool);
    case DType::kInt64: return arith<int64_t>(op, plan, a, b, b_numel, out, pool);
    case DType::kInt32: return arith<int32_t>(op, plan, a, b, b_numel, out, pool);
    case DType::kBool:
      if (op == BinaryOp::kEqual) return arith<uint8_t>(op, plan, a, b, b_numel, out, pool);
      break;
    default: break;
  }
  return Internal("binary_ref: unsupported dtype");
}

}  // namespace synet::ref
