// Element types and fixed-capacity shapes shared by the deploy file, the
// runtime and the offline tools. Shapes never allocate: run() handles them by
// value.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>

namespace synet {

// Values are stored in the deploy file: append only, never renumber.
enum class DType : uint8_t {
  kUndefined = 0,
  kFloat32 = 1,
  kInt64 = 2,
  kInt32 = 3,
  kUint8 = 4,
  kInt8 = 5,
  kBool = 6,  // one byte per element, 0 or 1
};
constexpr uint8_t kDTypeCount = 7;

size_t dtype_size(DType t);        // 0 for kUndefined
const char* dtype_name(DType t);   // "float32", ...

constexpr int kMaxRank = 8;

struct Shape {
  int rank = 0;
  std::array<int64_t, kMaxRank> dims{};

  Shape() = default;
  Shape(std::initializer_list<int64_t> d);

  int64_t operator[](int i) const { return dims[static_cast<size_t>(i)]; }
  int64_t& operator[](int i) { return dims[static_cast<size_t>(i)]; }
  // Product of dims (1 for a scalar). Caller must have validated dims >= 0.
  int64_t numel() const;
  bool operator==(const Shape& o) const;
  bool operator!=(const Shape& o) const { return !(*this == o); }
  std::string to_string() const;  // "1x3x224x224", "scalar" for rank 0
};

}  // namespace synet
