#include "ref/broadcast_ref.h"

namespace synet::ref {

BroadcastPlan make_broadcast_plan(const Shape& out, std::span<const Shape> operands) {
  BroadcastPlan p;
  p.num_operands = static_cast<int>(operands.size());
  p.numel = out.numel();
  // Full-rank strides, right-aligned as numpy does.
  std::array<std::array<int64_t, kMaxRank>, kMaxBroadcastOperands> strides{};
  for (int k = 0; k < p.num_operands; ++k) {
    const Shape& s = operands[static_cast<size_t>(k)];
    const int off = out.rank - s.rank;
    int64_t stride = 1;
    for (int d = out.rank - 1; d >= 0; --d) {
      const int sd = d - off;
      const int64_t n = sd >= 0 ? s[sd] : 1;
      strides[static_cast<size_t>(k)][static_cast<size_t>(d)] = (n == 1) ? 0 : stride;
      stride *= n;
    }
  }
  // Drop size-1 output dims, then merge a dim into its inner neighbour when every
  // operand steps across the pair as one contiguous (or fully broadcast) run.
  int r = 0;
  for (int d = 0; d < out.rank; ++d) {
    if (out[d] == 1) continue;
    const size_t ud = static_cast<size_t>(d);
    if (r > 0) {
      bool merge = true;
      const size_t prev = static_cast<size_t>(r - 1);
      for (int k = 0; k < p.num_operands; ++k) {
        const auto& st = strides[static_cast<size_t>(k)];
        const auto& pst = p.strides[static_cast<size_t>(k)];
        if (pst[prev] != st[ud] * out[d]) merge = false;
      }
      if (merge) {
        p.dims[prev] *= out[d];
        for (int k = 0; k < p.num_operands; ++k)
          p.strides[static_cast<size_t>(k)][prev] = strides[static_cast<size_t>(k)][ud];
        continue;
      }
    }
    p.dims[static_cast<size_t>(r)] = out[d];
    for (int k = 0; k < p.num_operands; ++k)
      p.strides[static_cast<size_t>(k)][static_cast<size_t>(r)] = strides[static_cast<size_t>(k)][ud];
    ++r;
  }
  if (r == 0) {
    p.dims[0] = 1;
    for (int k = 0; k < p.num_operands; ++k) p.strides[static_cast<size_t>(k)][0] = 0;
    r = 1;
  }
  p.rank = r;
  return p;
}

}  // namespace synet::ref
