// Numpy-style broadcasting iteration shared by the binary, Where and Expand
// kernels. The plan is built once at create(): adjacent dimensions that are
// laid out alike in every operand are merged, so equal shapes become one long
// contiguous run and per-channel/scalar operands become an inner loop over
// contiguous memory with a fixed value (stride 0) -- the cases g++ vectorizes.
#pragma once

#include <cstdint>
#include <span>

#include "synet/tensor_types.h"
#include "thread_pool.h"

namespace synet::ref {

constexpr int kMaxBroadcastOperands = 3;

struct BroadcastPlan {
  int rank = 1;  // collapsed rank, always >= 1
  int num_operands = 0;
  int64_t numel = 0;
  std::array<int64_t, kMaxRank> dims{};
  // Element strides per operand; 0 along dimensions the operand broadcasts.
  std::array<std::array<int64_t, kMaxRank>, kMaxBroadcastOperands> strides{};
};

// `out` must be the broadcast of `operands` (validated by infer()).
BroadcastPlan make_broadcast_plan(const Shape& out, std::span<const Shape> operands);

// Calls f(out_offset, offsets, len) over runs of `len` output elements along the
// innermost dimension; operand k's element for run position i is at
// offsets[k] + i * plan.strides[k][plan.rank - 1]. Runs in parallel on `pool`
// for large tensors; never allocates.
template <class F>
void broadcast_for_each(const BroadcastPlan& p, ThreadPool* pool, F&& f) {
  if (p.numel == 0) return;
  const int inner_dim = p.rank - 1;
  const int64_t inner = p.dims[static_cast<size_t>(inner_dim)];
  const int64_t rows = p.numel / inner;
  // Long rows are cut into chunks so a single huge run still spreads over threads.
  constexpr int64_t kChunk = 16384;
  const int64_t chunks_per_row = (inner + kChunk - 1) / kChunk;
  const int64_t units = rows * chunks_per_row;
  ThreadPool* use_pool = p.numel >= 32768 ? pool : nullptr;

  auto row_offsets = [&](int64_t row, int64_t* offs) {
    for (int k = 0; k < p.num_operands; ++k) offs[k] = 0;
    for (int d = inner_dim - 1; d >= 0; --d) {
      const int64_t dim = p.dims[static_cast<size_t>(d)];
      const int64_t i = row % dim;
      row /= dim;
      for (int k = 0; k < p.num_operands; ++k) offs[k] += i * p.strides[static_cast<size_t>(k)][static_cast<size_t>(d)];
    }
  };

  parallel_for(use_pool, units, [&](int64_t begin, int64_t end) {
    int64_t offs[kMaxBroadcastOperands] = {};
    if (chunks_per_row == 1) {
      // One unit per row: walk rows with an odometer instead of dividing per row.
      std::array<int64_t, kMaxRank> idx{};
      int64_t r = begin;
      for (int d = inner_dim - 1; d >= 0; --d) {
        const int64_t dim = p.dims[static_cast<size_t>(d)];
        idx[static_cast<size_t>(d)] = r % dim;
        r /= dim;
      }
      row_offsets(begin, offs);
      for (int64_t row = begin; row < end; ++row) {
        f(row * inner, static_cast<const int64_t*>(offs), inner);
        for (int d = inner_dim - 1; d >= 0; --d) {
          const size_t ud = static_cast<size_t>(d);
          if (++idx[ud] < p.dims[ud]) {
            for (int k = 0; k < p.num_operands; ++k) offs[k] += p.strides[static_cast<size_t>(k)][ud];
            break;
          }
          idx[ud] = 0;
          for (int k = 0; k < p.num_operands; ++k) offs[k] -= (p.dims[ud] - 1) * p.strides[static_cast<size_t>(k)][ud];
        }
      }
      return;
    }
    for (int64_t u = begin; u < end; ++u) {
      const int64_t row = u / chunks_per_row;
      const int64_t start = (u % chunks_per_row) * kChunk;
      const int64_t len = inner - start < kChunk ? inner - start : kChunk;
      row_offsets(row, offs);
      for (int k = 0; k < p.num_operands; ++k)
        offs[k] += start * p.strides[static_cast<size_t>(k)][static_cast<size_t>(inner_dim)];
      f(row * inner + start, static_cast<const int64_t*>(offs), len);
    }
  });
}

}  // namespace synet::ref
