#include "ref/reduce_ref.h"

#include <cmath>
#include <limits>

#include "thread_pool.h"

namespace synet {

ReduceParams make_reduce_params(ReduceKind kind, int rank, const int64_t* dims, const bool* reduced) {
  ReduceParams p;
  p.kind = kind;
  for (int i = 0; i < rank; ++i) {
    if (dims[i] == 1) continue;  // size-1 axes change nothing either way; 0 propagates
    if (p.rank > 0 && p.reduced[p.rank - 1] == reduced[i]) {
      p.dims[p.rank - 1] *= dims[i];
    } else {
      p.dims[p.rank] = dims[i];
      p.reduced[p.rank] = reduced[i];
      ++p.rank;
    }
  }
  return p;
}

void reduce_f32_ref(const ReduceParams& p, const float* x, float* y, ThreadPool* pool) {
  int64_t strides[8];
  int64_t out_count = 1, red_count = 1;
  int64_t s = 1;
  for (int i = p.rank - 1; i >= 0; --i) {
    strides[i] = s;
    s *= p.dims[i];
    if (p.reduced[i])
      red_count *= p.dims[i];
    else
      out_count *= p.dims[i];
  }
  parallel_for(pool, out_count, [&](int64_t begin, int64_t end) {
    for (int64_t o = begin; o < end; ++o) {
      // Base input offset of output o: decompose o over the kept axes.
      int64_t base = 0, rem = o;
      for (int i = p.rank - 1; i >= 0; --i) {
        if (p.reduced[i]) continue;
        base += (rem % p.dims[i]) * strides[i];
        rem /= p.dims[i];
      }
      double acc = p.kind == ReduceKind::kMax ? -std::numeric_limits<double>::infinity() : 0.0;
      bool nan = false;
      for (int64_t r = 0; r < red_count; ++r) {
        int64_t off = base, rr = r;
        for (int i = p.rank - 1; i >= 0; --i) {
          if (!p.reduced[i]) continue;
          off += (rr % p.dims[i]) * strides[i];
          rr /= p.dims[i];
        }
        const double v = x[off];
        switch (p.kind) {
          case ReduceKind::kSum:
          case ReduceKind::kMean: acc += v; break;
          case ReduceKind::kL2: acc += v * v; break;
          case ReduceKind::kMax:
            nan |= std::isnan(v);
            acc = v > acc ? v : acc;
            break;
        }
      }
      if (p.kind == ReduceKind::kMean) acc = red_count > 0 ? acc / static_cast<double>(red_count) : 0.0;
      if (p.kind == ReduceKind::kL2) acc = std::sqrt(acc);
      if (nan) acc = std::numeric_limits<double>::quiet_NaN();
      y[o] = static_cast<float>(acc);
    }
  });
}

}  // namespace synet
