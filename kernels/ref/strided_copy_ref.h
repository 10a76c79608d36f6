// Byte-generic strided gather: out[i0..ik] = in[offset + sum(i_d * stride_d)],
// with signed element strides. Transpose (permuted strides) and Slice
// (start offsets, negative steps) both lower onto it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "synet/tensor_types.h"
#include "thread_pool.h"

namespace synet::ref {

struct StridedCopy {
  int rank = 1;  // >= 1 after make_strided_copy
  std::array<int64_t, kMaxRank> dims{};     // output dims
  std::array<int64_t, kMaxRank> strides{};  // input element stride per output dim
  int64_t offset = 0;                       // input element offset of out[0...0]
  size_t elem_size = 1;
};

// Drops size-1 dims and merges dims that stay contiguous in the input.
StridedCopy make_strided_copy(int rank, const int64_t* dims, const int64_t* strides, int64_t offset, size_t elem_size);

void strided_copy_ref(const StridedCopy& p, const void* in, void* out, ThreadPool* pool);

}  // namespace synet::ref
