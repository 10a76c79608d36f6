#include "ref/cast_ref.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

namespace synet::ref {

namespace {

template <class To, class From>
To convert(From x) {
  if constexpr (std::is_same_v<To, bool>) {
    return x != From{0};
  } else if constexpr (std::is_floating_point_v<From> && std::is_integral_v<To>) {
    if (std::isnan(x)) return To{0};
    // Compare in double: the limits of int64 are not exactly representable in float.
    const double d = static_cast<double>(x);
    if (d <= static_cast<double>(std::numeric_limits<To>::min())) return std::numeric_limits<To>::min();
    if (d >= static_cast<double>(std::numeric_limits<To>::max())) return std::numeric_limits<To>::max();
    return static_cast<To>(d);
  } else {
    return static_cast<To>(x);
  }
}

template <class To, class From>
void cast_t(const void* in, void* out, int64_t n, ThreadPool* pool) {
  const From* src = static_cast<const From*>(in);
  To* dst = static_cast<To*>(out);
  constexpr int64_t kBlock = 16384;
  parallel_for(n >= 2 * kBlock ? pool : nullptr, (n + kBlock - 1) / kBlock, [&](int64_t b, int64_t e) {
    const int64_t end = e * kBlock < n ? e * kBlock : n;
    for (int64_t i = b * kBlock; i < end; ++i) {
      if constexpr (std::is_same_v<From, bool>) {
        // Bool tensors are bytes; any non-zero byte is true.
        uint8_t byte;
        std::memcpy(&byte, &src[i], 1);
        dst[i] = static_cast<To>(byte != 0 ? 1 : 0);
      } else {
        dst[i] = convert<To>(src[i]);
      }
    }
  });
}

template <class From>
bool cast_from(DType to, const void* in, void* out, int64_t n, ThreadPool* pool) {
  switch (to) {
    case DType::kFloat32: cast_t<float, From>(in, out, n, pool); return true;
    case DType::kInt64: cast_t<int64_t, From>(in, out, n, pool); return true;
    case DType::kInt32: cast_t<int32_t, From>(in, out, n, pool); return true;
    case DType::kUint8: cast_t<uint8_t, From>(in, out, n, pool); return true;
    case DType::kInt8: cast_t<int8_t, From>(in, out, n, pool); return true;
    case DType::kBool: cast_t<bool, From>(in, out, n, pool); return true;
    case DType::kUndefined: return false;
  }
  return false;
}

}  // namespace

bool cast_ref(DType from, DType to, const void* in, void* out, int64_t n, ThreadPool* pool) {
  switch (from) {
    case DType::kFloat32: return cast_from<float>(to, in, out, n, pool);
    case DType::kInt64: return cast_from<int64_t>(to, in, out, n, pool);
    case DType::kInt32: return cast_from<int32_t>(to, in, out, n, pool);
    case DType::kUint8: return cast_from<uint8_t>(to, in, out, n, pool);
    case DType::kInt8: return cast_from<int8_t>(to, in, out, n, pool);
    case DType::kBool: return cast_from<bool>(to, in, out, n, pool);
    case DType::kUndefined: return false;
  }
  return false;
}

}  // namespace synet::ref
